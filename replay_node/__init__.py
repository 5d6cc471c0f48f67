"""replay_node: plays a recorded bag back on its topics, with /clock (see replay_node.node)."""
