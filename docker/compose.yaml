# A multi-host layout on one compose network: a router, the world, two agents and the monitor,
# every role a zenoh client of the router. On real hosts, run the same commands with
# --connect tcp/<router-host>:7447.
#   docker compose -f docker/compose.yaml up --build
name: tether
x-tether: &tether
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: tether:latest
  depends_on: [router]

services:
  router:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: tether:latest
    command: ["router", "--listen", "tcp/0.0.0.0:7447"]
    ports: ["7447:7447"]

  world:
    <<: *tether
    command: ["world", "paper", "--run", "paper", "--mode", "client", "--connect", "tcp/router:7447",
              "--monitors", "1", "--start-timeout", "120"]

  agent-0:
    <<: *tether
    command: ["agent", "--run", "paper", "--robots", "0-15", "--mode", "client", "--connect", "tcp/router:7447"]

  agent-1:
    <<: *tether
    command: ["agent", "--run", "paper", "--robots", "16-31", "--mode", "client", "--connect", "tcp/router:7447"]

  monitor:
    <<: *tether
    command: ["monitor", "--run", "paper", "--mode", "client", "--connect", "tcp/router:7447",
              "--out", "/data/paper.mcap", "--summary", "/data/paper.json"]
    volumes: ["../runs:/data"]
