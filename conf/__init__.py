"""Hydra configs of ceer, packaged as ``ceer_conf`` so installed scripts find them.

Importing the package registers each task's typed settings (``ceer_envs.registry.TASKS``) in
Hydra's ConfigStore as an option of the ``task`` group, so ``task.*`` is checked when a config
is composed: an unknown field or a value of the wrong type is an error naming the field.
"""

from hydra.core.config_store import ConfigStore

from ceer_envs.registry import TASKS

TASK_OPTIONS = {"g1_stand": "CEER/G1Stand-v0", "g1_track": "CEER/G1Track-v0", "g1_ee_root": "CEER/G1EERoot-v0",
               "g1_walk": "CEER/G1Walk-v0"}
"""Options of the ``task`` config group and the task id whose settings each one holds."""


def register_configs() -> None:
    store = ConfigStore.instance()
    for option, task_id in TASK_OPTIONS.items():
        store.store(group="task", name=option, node=TASKS[task_id].settings)


register_configs()
