// A Foxglove viewer on the @foxglove/ws-protocol client library, which speaks the protocol's
// original subprotocol name (foxglove.websocket.v1), as Lichtblick and older Foxglove builds do.
// It subscribes to the run's connectivity and target changes, publishes a target on
// /leader/target once it has seen a few ticks, and prints one JSON line per thing it saw.
//   node --experimental-websocket legacy_viewer.cjs URL NODE_MODULES X Y
const path = require("path");
const [url, modules, x, y] = process.argv.slice(2);
const { FoxgloveClient } = require(path.join(modules, "@foxglove/ws-protocol"));

const say = (what) => process.stdout.write(JSON.stringify(what) + "\n");
const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const topics = new Map(); // subscription id -> topic
let ticks = 0;
let target = null;

client.on("error", (error) => say({ error: String(error) }));
client.on("open", () => say({ subprotocol: ws.protocol }));
client.on("serverInfo", (info) => say({ serverInfo: info.name, capabilities: info.capabilities }));
client.on("advertise", (channels) => {
  for (const channel of channels) {
    if (channel.topic === "/monitor/connectivity" || channel.topic === "/world/target") {
      topics.set(client.subscribe(channel.id), channel.topic);
    }
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const topic = topics.get(subscriptionId);
  const bytes = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
  if (topic === "/monitor/connectivity" && ++ticks === 5) {
    target = client.advertise({ topic: "/leader/target", encoding: "json", schemaName: "foxglove.Point3" });
    say({ ticks });
    client.sendMessage(target, new TextEncoder().encode(JSON.stringify({ x: Number(x), y: Number(y), z: 0 })));
  } else if (topic === "/world/target") {
    say({ targetChange: bytes.toString("base64") });
    client.close();
    process.exit(0);
  }
});
client.on("close", () => {
  say({ closed: true });
  process.exit(1);
});
setTimeout(() => {
  say({ error: "timed out" });
  process.exit(2);
}, 60000);
