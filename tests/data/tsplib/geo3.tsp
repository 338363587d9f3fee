NAME : geo3
COMMENT : the first three cities of burma14 (TSPLIB: d(1,2) = 153, d(1,3) = 510, d(2,3) = 422)
TYPE : TSP
DIMENSION : 3
EDGE_WEIGHT_TYPE : GEO
NODE_COORD_SECTION
   1  16.47       96.10
   2  16.47       94.44
   3  20.09       92.54
EOF
