NAME : tsp_euc6
COMMENT : hand-made; distances checkable by hand (3-4-5 triangles, one x.5 rounding)
TYPE : TSP
DIMENSION : 6
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
2 3 4
3 6 0
4 3 -4
5 1.5 0
6 3 0
