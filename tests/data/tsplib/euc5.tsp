NAME : euc5
COMMENT : hand-checked EUC_2D pairs: d(1,2)=5 (3-4-5), d(1,3)=1 (sqrt 2 = 1.414 -> 1), d(1,4)=2 (1.5 rounds up), d(1,5)=3 (2.5 rounds up)
TYPE : TSP
DIMENSION : 5
EDGE_WEIGHT_TYPE : EUC_2D
NODE_COORD_SECTION
1 0 0
2 3 4
3 1 1
4 1.5 0
5 0 2.5
EOF
