# A lab set-up: the simulated plant, a key directory of operator stations, status once a second.
machine: ../machines/ze205e.yaml
bus: sim:ze205e
lcm: memq://
key_file: /etc/excavatord/stations
realtime: try
priority: 42
seed: 7
status_interval_s: 1.5
