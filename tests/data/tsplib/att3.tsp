NAME : att3
COMMENT : ATT: d(1,2): r = sqrt(100/10) = 3.162, nint 3 < r -> 4; d(1,3): r = sqrt(2500/10) = 15.81, nint 16 -> 16
TYPE : TSP
DIMENSION : 3
EDGE_WEIGHT_TYPE : ATT
NODE_COORD_SECTION
1 0 0
2 10 0
3 30 40
EOF
