"""ROS 2 helpers every node of the project uses.

``node_main`` (the shared ``main()``), ``params`` (ROS parameters from the config
dataclasses), ``qos`` (the loop's history depth), ``odometry`` (the body state into
/odom and odom -> base_link) and ``typestore`` (rosbags types for bags and for decoding
the per-tick inputs).
"""
