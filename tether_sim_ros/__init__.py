"""The ROS 2 side of tether_sim: what the nodes share, and the recorder and replay nodes.

Everything that imports rclpy or a message package lives here or in the node packages
(``gust_node``, ``aerostat_node``); the physics core ``tether_sim`` imports neither. What the topics
carry is decided in the core (:mod:`tether_sim.messages`); this package only copies those plain
fields into rclpy messages (:mod:`.conversions`), declares parameters (:mod:`.parameters`) and runs
nodes (:mod:`.runner`).
"""
