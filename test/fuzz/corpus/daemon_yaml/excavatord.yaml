# excavatord daemon configuration, installed as /etc/excavatord/excavatord.yaml.
# Flags on the command line override these (excavatord --help).
machine: machine.yaml            # the machine file (relative to this file): see config/machines/
bus: socketcan:can0              # socketcan:IF | cannelloni:HOST:PORT[:LOCAL] | sim[:PLANT]
lcm: udpm://239.255.76.67:7667?ttl=0
key_file: /etc/excavatord/command.key   # MAC key (64 hex digits), or a directory of <client_id>.key; 0400 excavatord
realtime: enforce                # on the cab PC the loop must get SCHED_FIFO and locked memory
priority: 80
status_interval_s: 0             # no console status line under systemd
