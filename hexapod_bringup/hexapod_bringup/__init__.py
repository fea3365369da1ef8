"""Bring-up and experiments for the hexapod packages.

Bring-up and experiments: the launch file, the scenario tool (scenario format, the in-process and
ros backends, metrics, plots, videos, report), the bag recorder, the ``walk_command`` publisher and
the demo (``./dev demo``).
"""
