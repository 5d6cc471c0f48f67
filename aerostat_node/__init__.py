"""aerostat_node: the coupled aerostat-tether simulator node (see aerostat_node.node)."""
