%YAML:1.0
---
names:
   - "1"
K_1:
   rows: 3
   cols: 3
   dt: d
   data: [ 600., 0., 352., 0.,
       600., 288., 0., 0., 1. ]
dist_1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
