# homeward-perception on a Jetson-class companion: off the control loop's core (the unit's
# CPUAffinity=0-2), its map in the state directory, a flight log per run. Copy to
# /etc/homeward/perception.yaml; every key not here keeps config/perception.yaml's default.
map_dir: /var/lib/homeward/map
localization_thread: true
flight_log:
  dir: /var/log/homeward
