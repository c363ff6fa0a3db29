"""Deployment of the exported student, apart from the training code: its ONNX contract
(:mod:`~ceer_rl.deploy.contract`), the robot's sensors and motor drivers in simulation
(:mod:`~ceer_rl.deploy.robot`), the command sources (:mod:`~ceer_rl.deploy.commands`) and the
sim-to-sim loop (:mod:`~ceer_rl.deploy.sim2sim`). Nothing here imports torch or the vector env.
"""
