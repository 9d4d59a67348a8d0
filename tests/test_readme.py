"""The README's images are files of the repository, small enough to be looked at: a broken
link or a multi-MB GIF is what a user sees first."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_IMAGE_BYTES = 800_000


def _images() -> list[str]:
    if not README.is_file():  # an installed wheel has no README beside the tests
        pytest.skip("README.md is part of the source checkout")
    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", README.read_text(encoding="utf-8"))


def test_the_readme_shows_its_images() -> None:
    links = _images()
    assert {Path(x).name for x in links} >= {"push_recovery.gif", "survival_polar.png"}
    for link in links:
        assert not link.startswith(("http:", "https:")), f"{link}: images live in the repository"
        path = ROOT / link
        assert path.is_file(), f"README links {link}, which is not in the repository"
        assert 0 < path.stat().st_size <= MAX_IMAGE_BYTES, f"{link}: {path.stat().st_size} bytes"


def test_the_gif_is_a_clip() -> None:
    """More than a still: the GIF holds frames of an episode."""
    from PIL import Image

    gif = ROOT / "docs" / "images" / "push_recovery.gif"
    if not gif.is_file():
        pytest.skip("docs/ is part of the source checkout")
    with Image.open(gif) as im:
        assert im.n_frames >= 20
