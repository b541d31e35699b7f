# excavatord daemon configuration, installed as /etc/excavatord/excavatord.yaml.
# Flags on the command line override these (excavatord --help).
machine: machine.yaml            # the machine file (relative to this file): see config/machines/
bus: socketcan:can0              # socketcan:IF | cannelloni:HOST:PORT[:LOCAL] | sim[:PLANT]
lcm: udpm://239.255.76.67:7667?ttl=0
# Per-station keys: one <client_id>.key (64 hex digits, 0400 excavatord) per operator station;
# add one with `exc-teleop keygen /etc/excavatord/keys/NAME.key`, revoke it by removing the file.
# A single key file shared by every station is possible (a lab), but then any holder of the key
# may sign as any client id.
key_file: /etc/excavatord/keys
realtime: enforce                # on the cab PC the loop must get SCHED_FIFO and locked memory
priority: 80
status_interval_s: 0             # no console status line under systemd
