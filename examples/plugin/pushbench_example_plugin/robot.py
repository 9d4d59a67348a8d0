"""``kidlarge``: pushbench's kid-size humanoid scaled by 1.2, built when first imported.

The MJCF is the kid-size one Froude-scaled (lengths x 1.2, masses x 1.2^3, servo torques and
gains x 1.2^4: ``scale_mjcf``) and written once per machine into the temporary folder; the
configs (gait, kick, lunge and capture steps, falls, reflex) are the kid-size ones scaled the
same way (``froude_scale``), not tuned on it.
"""

import dataclasses
import hashlib
import os
import tempfile
from pathlib import Path

from pushbench.envs.robots import get_robot
from pushbench.envs.robots.scaling import REFLEX_DEFAULTS, froude_scale, scale_mjcf

NAME = "kidlarge"
RATIO = 1.2
SEED_BLOCK = 9  # its suites' seeds: a block of its own (pushbench make-suites --robot)


def _model_dir() -> Path:
    """The scaled MJCF, built once: a folder named by what it was built from, written to a
    private folder first and renamed, so parallel workers never see half a model."""
    kid = get_robot("kidsize").spec
    source = b"".join(p.read_bytes() for p in sorted(Path(kid.scene_xml).parent.glob("*.xml")))
    key = hashlib.sha256(source + repr(RATIO).encode()).hexdigest()[:16]
    final = Path(tempfile.gettempdir()) / f"pushbench-{NAME}-{key}"
    if not (final / "scene.xml").is_file():
        build = Path(tempfile.mkdtemp(prefix=f".{final.name}-"))
        scale_mjcf(kid.scene_xml, build, RATIO, NAME)
        try:
            os.replace(build, final)
        except OSError:  # another process won the race: its copy is the same
            pass
    return final


KID = get_robot("kidsize")
SPEC = dataclasses.replace(KID.spec, name=NAME, scene_xml=_model_dir() / "scene.xml")
ROBOT = froude_scale(KID, SPEC, RATIO, reflex_defaults=REFLEX_DEFAULTS, seed_block=SEED_BLOCK)
