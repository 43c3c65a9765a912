NAME: tsp_att4
TYPE: TSP
COMMENT: hand-made ATT: (0,0)-(10,0): r = sqrt(10) = 3.16, t = 3 < r -> 4; (0,0)-(30,10): r = 10 -> 10
DIMENSION: 4
EDGE_WEIGHT_TYPE: ATT
NODE_COORD_SECTION
1 0 0
2 10 0
3 30 10
4 0 20
