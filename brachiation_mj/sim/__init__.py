"""Running swings in MuJoCo: hands and grasps, verification of a tracked swing, the ladder's
traversal (its rules, the swings' plans and trackers, the gait that runs it, its results),
scenarios of a robot unlike the planned one and their sensing."""
