"""Neighbour lists: the fixed-capacity padded rows plus flat overflow list that every
pair sum runs over (:mod:`~jaxspmhd.neighbours.lists`), built on the host by the numba
cell search (:mod:`~jaxspmhd.neighbours.cell_search`) or a k-d tree."""

from jaxspmhd.neighbours.lists import NeighbourList, build_neighbour_list, is_valid

__all__ = ["NeighbourList", "build_neighbour_list", "is_valid"]
