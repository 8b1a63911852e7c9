// The WebSocket stream /api/v1/stream, reconnecting by itself: listeners see every
// message and every change of the connection's state.

import type { StreamMessage } from './api';
import { withToken } from './session';

export type Connection = 'connecting' | 'open' | 'closed';

type Listener = (m: StreamMessage) => void;
type StateListener = (c: Connection, detail: string) => void;

export class Stream {
  private socket: WebSocket | null = null;
  private listeners: Listener[] = [];
  private stateListeners: StateListener[] = [];
  private retryMs = 250;
  private lastMessage = 0;
  /** The sequence number the next event must carry (null: not known yet). */
  private nextSeq: number | null = null;
  /** Gaps seen in the events' sequence, each followed by a resync. */
  gaps = 0;
  state: Connection = 'connecting';

  constructor(private readonly url = Stream.defaultUrl()) {
    this.open();
    // A socket that goes quiet without closing (a stalled proxy, a sleeping laptop)
    // is treated as lost.
    window.setInterval(() => {
      if (this.state === 'open' && performance.now() - this.lastMessage > 3000) this.socket?.close();
    }, 1000);
  }

  static defaultUrl(): string {
    const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
    return `${scheme}//${location.host}/api/v1/stream`;
  }

  onMessage(l: Listener): void {
    this.listeners.push(l);
  }

  onState(l: StateListener): void {
    this.stateListeners.push(l);
    l(this.state, '');
  }

  private setState(c: Connection, detail: string): void {
    this.state = c;
    for (const l of this.stateListeners) l(c, detail);
  }

  private open(): void {
    this.setState('connecting', '');
    // The token rides in the query (a WebSocket cannot carry a header); read at each
    // reconnect, so a new sign-in takes effect.
    const socket = new WebSocket(withToken(this.url));
    this.socket = socket;
    socket.onopen = () => {
      this.retryMs = 250;
      this.lastMessage = performance.now();
      this.setState('open', '');
    };
    socket.onmessage = (e) => {
      this.lastMessage = performance.now();
      let m: StreamMessage;
      try {
        m = JSON.parse(e.data as string) as StreamMessage;
      } catch {
        return;
      }
      // Events carry a sequence number: a gap means one was lost, so reconnect and
      // resync from the next snapshot, which carries the whole state.
      if (m.type === 'hello') {
        this.nextSeq = m.next_seq ?? null;
        return;
      }
      if (m.type === 'event' && typeof m.seq === 'number') {
        if (this.nextSeq !== null && m.seq !== this.nextSeq) {
          this.gaps += 1;
          socket.close();
          return;
        }
        this.nextSeq = m.seq + 1;
      }
      for (const l of this.listeners) l(m);
    };
    socket.onclose = () => {
      if (this.socket !== socket) return;
      const wait = this.retryMs;
      this.retryMs = Math.min(this.retryMs * 2, 5000);
      this.setState('closed', `retrying in ${(wait / 1000).toFixed(1)} s`);
      window.setTimeout(() => this.open(), wait);
    };
  }
}
