// The WebSocket to flatland-server (/ws, flatland.v1): binary protobuf envelopes, reconnect
// with resume (the caller subscribes again from the version it holds), received bytes and
// latency for the HUD.
import { decodeServerMessage, Envelope, SUBPROTOCOL } from "./protocol.js";

export class Connection {
  // handlers: {open(), close(), message(ServerMessage)}
  constructor(url, handlers) {
    this.url = url;
    this.handlers = handlers;
    this.envelope = new Envelope();
    this.bytesReceived = 0;
    this.latencyMs = null;
    this.state = "connecting";
    this.connect();
  }

  connect() {
    this.state = "connecting";
    const ws = new WebSocket(this.url, SUBPROTOCOL);
    ws.binaryType = "arraybuffer";
    ws.onopen = () => {
      this.state = "connected";
      this.handlers.open();
    };
    ws.onmessage = (event) => {
      this.bytesReceived += event.data.byteLength;
      const message = decodeServerMessage(new Uint8Array(event.data));
      const sent = message.header?.sentUnixUs;
      if (sent) this.latencyMs = Math.max(0, Date.now() - Number(sent / 1000n));
      this.handlers.message(message);
    };
    ws.onclose = () => {
      this.state = "reconnecting";
      this.handlers.close();
      setTimeout(() => this.connect(), 1000);
    };
    ws.onerror = () => ws.close();
    this.ws = ws;
  }

  // Sends a ClientMessage body ({case, value}); returns its sequence number, or null when the
  // socket is not open.
  send(body) {
    if (this.ws.readyState !== WebSocket.OPEN) return null;
    const { bytes, seq } = this.envelope.encode(body);
    this.ws.send(bytes);
    return seq;
  }
}
