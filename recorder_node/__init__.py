"""recorder_node: the suite's topics into one rosbag2-compatible MCAP file (see recorder_node.node)."""
