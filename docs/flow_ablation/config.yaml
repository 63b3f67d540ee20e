groups:
  bow:
  - runs/reproduce/current_bow/policy.pt
  bow+los:
  - runs/reproduce/current_bow_los/policy.pt
  course:
  - docs/flow/training/seed0/policy.pt
speeds:
- 0.1
- 0.2
- 0.3
directions:
- 0
- 45
- 90
- 135
- 180
- 225
- 270
- 315
stages:
- 1
twins:
- full
conditions:
- 01-Ideal
- cur0.10@000
- cur0.10@045
- cur0.10@090
- cur0.10@135
- cur0.10@180
- cur0.10@225
- cur0.10@270
- cur0.10@315
- cur0.20@000
- cur0.20@045
- cur0.20@090
- cur0.20@135
- cur0.20@180
- cur0.20@225
- cur0.20@270
- cur0.20@315
- cur0.30@000
- cur0.30@045
- cur0.30@090
- cur0.30@135
- cur0.30@180
- cur0.30@225
- cur0.30@270
- cur0.30@315
