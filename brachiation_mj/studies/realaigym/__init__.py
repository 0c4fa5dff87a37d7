"""The RealAIGym robustness protocol on the swing-and-grasp task.

The robustness leaderboard of the RealAIGym double-pendulum benchmark
(dfki-ric-underactuated-lab/double_pendulum) scores a controller by six criteria -- model
errors, velocity noise, torque noise, torque response, time delay, torque pulses -- each a
share in [0, 1], and overall by their mean. This subpackage states the criteria for this robot
(:mod:`.criteria`, with each scaling), plays one perturbed episode (:mod:`.perturbation`,
:mod:`.episode`), scores the outcomes as the benchmark does (:mod:`.scoring`) and runs the
whole protocol on the Dask layer (:mod:`.protocol`). Success is the task's own grasp.
"""
