"""System identification: from a robot's logs to its parameters, with ``mujoco.sysid``.

- :mod:`~brachiation_mj.sysid.log`: the log format (time, encoder angles, voltages, currents).
- :mod:`~brachiation_mj.sysid.plant`: a robot with its two motors and sensing delay, and its model.
- :mod:`~brachiation_mj.sysid.params_file`: the TOML parameter file every command reads.
- :mod:`~brachiation_mj.sysid.excitation`: voltage schedules for a robot hanging from one bar.
- :mod:`~brachiation_mj.sysid.recording`: a simulated run playing a schedule, written as a log.
- :mod:`~brachiation_mj.sysid.identification`: the fit with ``mujoco.sysid`` and its intervals.
- :mod:`~brachiation_mj.sysid.identifiability`: which parameters the logs determine.
- :mod:`~brachiation_mj.sysid.report`: measured against simulated traces, written to a folder.

The identification modules need the ``sysid`` extra (``pip install brachiation_mj[sysid]``);
the log, plant and parameter-file modules do not.
"""
