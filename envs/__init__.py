"""ceer_envs: batched MuJoCo environments of the Unitree G1 for the CEER controller.

Importing this package registers every task with Gymnasium, so both
``gym.make_vec("CEER/G1Stand-v0", num_envs=N)`` (after ``import ceer_envs``) and
``gym.make_vec("ceer_envs:CEER/G1Stand-v0", num_envs=N)`` work.
"""

from ceer_envs.registry import TASKS, make_task_cfg, make_vec_env, register_all

register_all()

__all__ = ["TASKS", "make_task_cfg", "make_vec_env", "register_all"]
