"""Semantic perception: image -> semantic map, ontology, and the conversion Phi to the occupancy grid."""
