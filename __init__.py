"""pushbench: a Gymnasium benchmark for humanoid push recovery in MuJoCo.

The package implements Radkhah et al., "Simple yet effective technique for robust real-time
instability detection for humanoid robots using minimal sensor input" (CLAWAR 2010).
"""

__version__ = "0.8.0"

from pushbench.envs.registration import register_envs as _register_envs

_register_envs()
