"""gust_node: the /wind publisher node (see gust_node.node)."""
