# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
The offline side: bags in and out, checks of recorded torques, many bags at once, identification.

Four subpackages, each with its public names in ``__all__``:

- :mod:`invdyn_ros.bag.bagio`: rosbag2 (MCAP, sqlite3) and ROS 1 bags read and written
  without ROS, messages to arrays ordered by joint name and back, pairing by stamp; the rclpy
  player and recorder (``invdyn_play``, ``invdyn_record``) are its modules ``player`` and
  ``recorder`` (``io`` would shadow the standard library's module);
- :mod:`invdyn_ros.bag.check`: ``invdyn_check``'s pass over one bag, its reports, and the judge of
  a live node's recorded answers;
- :mod:`invdyn_ros.bag.fleet`: many bags (local processes or Ray), per-time-range tasks, the
  table and the trend;
- :mod:`invdyn_ros.bag.identify`: ``invdyn_identify`` and ``invdyn_excite``.

``invdyn_ros.bag.extras`` loads the tools' optional dependencies (``invdyn_ros[tools]``).
Importing this package loads none of them.
"""
__all__ = ['bagio', 'check', 'fleet', 'identify']
