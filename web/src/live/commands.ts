// Stop and fault reset, enabled only in the modes where they mean something. The
// E-stop is in the header, always.

import { api, type Status } from '../api';
import { gate, h } from '../dom';
import { command, toToast, type Notify } from '../outcome';

export class Commands {
  readonly el: HTMLElement;
  private readonly stop = h('button', { type: 'button', id: 'stop', class: 'cmd' }, 'Stop');
  private readonly reset = h('button', { type: 'button', id: 'fault-reset', class: 'cmd' }, 'Fault reset');

  constructor(notify: Notify) {
    const send = (path: '/observations/stop' | '/faults/reset', what: string) => command(what, () => api.post(path), toToast(notify));
    this.stop.addEventListener('click', () => void send('/observations/stop', 'controlled stop'));
    this.reset.addEventListener('click', () => void send('/faults/reset', 'fault reset'));
    this.el = h('div', { class: 'panel commands' }, this.stop, this.reset);
    this.update(null, false);
  }

  update(s: Status | null, connected: boolean): void {
    const mode = s?.mode ?? '';
    if (!connected) {
      gate(this.stop, false, 'the console does not answer', '');
      gate(this.reset, false, 'the console does not answer', '');
      return;
    }
    gate(
      this.stop,
      mode === 'tracking',
      mode === 'stopping' ? 'already stopping' : 'nothing is running',
      'a controlled stop of the observation (POST /observations/stop)',
    );
    gate(
      this.reset,
      mode === 'fault' || mode === 'estopped',
      'no fault or E-stop to reset',
      'clears the fault or E-stop once its cause is gone (POST /faults/reset)',
    );
  }
}
