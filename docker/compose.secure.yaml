# The layout of compose.yaml under the secure profile (docs/deploy.md): the router listens on TLS
# only, every client proves its role with a user and password, and the router's access control
# lets each role publish only its own keys.
#
#   docker/secure/make-certs.sh docker/secure/certs        # a TEST CA and certificates, not committed
#   docker compose -f docker/compose.secure.yaml up --build                   # two agents
#   docker compose -f docker/compose.secure.yaml up --build --scale agent=4   # four
#
# The credentials are the TEST-ONLY ones of docker/secure (credentials.example.txt and the
# passwords in world/agent/monitor.json5). For anything else, point TETHER_SECURE at a folder of
# your own configs, TETHER_CREDENTIALS at your dictionary and TETHER_CERTS at your certificates.
name: tether-secure
x-tether: &tether
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: tether:latest
  depends_on:
    router:
      condition: service_healthy

services:
  router:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: tether:latest
    command: ["router", "--listen", "tls/0.0.0.0:7447", "--zenoh-config", "/etc/tether/secure/router.json5"]
    ports: ["7447:7447"]
    volumes:
      - ${TETHER_SECURE:-./secure}/router.json5:/etc/tether/secure/router.json5:ro
      - ${TETHER_CREDENTIALS:-./secure/credentials.example.txt}:/etc/tether/secure/credentials.txt:ro
      - ${TETHER_CERTS:-./secure/certs}/router.pem:/etc/tether/secure/certs/router.pem:ro
      - ${TETHER_CERTS:-./secure/certs}/router.key:/etc/tether/secure/certs/router.key:ro
    healthcheck: # listening (a TCP connect; the TLS and the credentials are the clients' part)
      test: ["CMD", "python", "-c", "import socket; socket.create_connection(('127.0.0.1', 7447), 2)"]
      interval: 2s
      timeout: 3s
      retries: 30

  world:
    <<: *tether
    command: ["world", "paper", "--run", "paper", "--mode", "client",
              "--zenoh-config", "/etc/tether/secure/world.json5", "--monitors", "1", "--start-timeout", "120"]
    volumes:
      - ${TETHER_SECURE:-./secure}/world.json5:/etc/tether/secure/world.json5:ro
      - ${TETHER_CERTS:-./secure/certs}/ca.pem:/etc/tether/secure/certs/ca.pem:ro

  agent: # scalable, as in compose.yaml: `--scale agent=N`
    <<: *tether
    command: ["agent", "--adopt", "--run", "paper", "--mode", "client",
              "--zenoh-config", "/etc/tether/secure/agent.json5"]
    deploy:
      replicas: 2
    volumes:
      - ${TETHER_SECURE:-./secure}/agent.json5:/etc/tether/secure/agent.json5:ro
      - ${TETHER_CERTS:-./secure/certs}/ca.pem:/etc/tether/secure/certs/ca.pem:ro

  monitor:
    <<: *tether
    command: ["monitor", "--run", "paper", "--mode", "client",
              "--zenoh-config", "/etc/tether/secure/monitor.json5",
              "--out", "/data/paper.mcap", "--summary", "/data/paper.json"]
    volumes:
      - ../runs:/data
      - ${TETHER_SECURE:-./secure}/monitor.json5:/etc/tether/secure/monitor.json5:ro
      - ${TETHER_CERTS:-./secure/certs}/ca.pem:/etc/tether/secure/certs/ca.pem:ro
