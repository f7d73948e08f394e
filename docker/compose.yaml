# A multi-host layout on one compose network: a router, the world, the monitor and a scalable
# agent service, every role a zenoh client of the router. On real hosts, run the same commands
# with --connect tcp/<router-host>:7447.
#   docker compose -f docker/compose.yaml up --build                   # two agents
#   docker compose -f docker/compose.yaml up --build --scale agent=4   # four
# Each agent replica runs `tether agent --adopt` with no fixed robots and its own id (from its zenoh
# session): the adopters that see each other split the robots within one robot, whenever each
# joins, and again when one leaves (docs/protocol.md, "Claims and membership"; measured in
# docs/reliability.md). An agent started with `--robots` steers those before any adopter.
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

  agent: # scalable: no container_name, no host port, no fixed --robots or --id
    <<: *tether
    command: ["agent", "--adopt", "--run", "paper", "--mode", "client", "--connect", "tcp/router:7447"]
    deploy:
      replicas: 2 # `--scale agent=N` overrides it

  monitor:
    <<: *tether
    command: ["monitor", "--run", "paper", "--mode", "client", "--connect", "tcp/router:7447",
              "--out", "/data/paper.mcap", "--summary", "/data/paper.json"]
    volumes: ["../runs:/data"]
