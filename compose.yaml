# The distributed layout of docs/DEPLOYMENT.md as containers on one private network: the
# console (main control), a plant node serving the actuators and the winches (micro and
# macro tuning: one simulated machine, so both devices move the same cabin), and a tracker
# node (measurement) that bridges the plant node's laser head.
#   docker compose up -d          (podman-compose up -d)
# FEEDTRACK_IMAGE names an image built already (default: built here as `feedtrack`);
# FEEDTRACK_HTTP_PORT the console's published port (default 8080); FEEDTRACK_PROFILE the
# profile every container reads (default the image's sim-50m-zenoh.toml).
name: feedtrack

x-node: &node
  image: ${FEEDTRACK_IMAGE:-feedtrack}
  cap_add: [SYS_NICE]
  depends_on: [console]
  restart: "no"

services:
  console:
    image: ${FEEDTRACK_IMAGE:-feedtrack}
    build: .
    command: ["feedtrack", "serve", "--listen", "0.0.0.0:8080", "--db", "/data/feedtrack.db",
              "--profile", "${FEEDTRACK_PROFILE:-/etc/feedtrack/profiles/sim-50m-zenoh.toml}",
              "--bus", "tcp/0.0.0.0:7447"]
    ports: ["127.0.0.1:${FEEDTRACK_HTTP_PORT:-8080}:8080"]
    volumes: ["feedtrack-data:/data"]
    cap_add: [SYS_NICE]

  plant:
    <<: *node
    command: ["feedtrack", "node", "actuators", "winches",
              "--profile", "${FEEDTRACK_PROFILE:-/etc/feedtrack/profiles/sim-50m-zenoh.toml}",
              "--bus", "tcp/console:7447"]

  tracker:
    <<: *node
    command: ["feedtrack", "node", "tracker", "--laser", "bus",
              "--profile", "${FEEDTRACK_PROFILE:-/etc/feedtrack/profiles/sim-50m-zenoh.toml}",
              "--bus", "tcp/console:7447"]

volumes:
  feedtrack-data:
