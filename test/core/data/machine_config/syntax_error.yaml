schema_version: 1
name: "broken"
arm:
  l1_m: [5.7
  l2_m: 2.925
