// The console's REST API under /api/v1: calls signed with the session's token, typed by
// the OpenAPI document (`api-schema.d.ts`, generated from the snapshot web/openapi.json
// at build time), and errors that carry the server's own reason so the page can show
// it as it is.

import type { components, paths } from './api-schema';
import { retryAfterS } from './answer';
import { token } from './session';

/** The document's named schemas: `Schemas['StatusBody']` is `GET /status`'s answer. */
export type Schemas = components['schemas'];

/** A request that did not get the answer its path's type promises: a refusal, the
 * console not answering (status 0), or a 202, whose `accepted` says where its outcome
 * will be (`outcome.ts` follows it). */
export class ApiError extends Error {
  constructor(
    readonly status: number,
    readonly reason: string,
    /** A 429's `Retry-After`, s. */
    readonly retryAfterS: number | null = null,
    /** A 202's body. */
    readonly accepted: Schemas['Accepted'] | null = null,
  ) {
    super(reason);
  }
}

async function call(method: string, path: string, body?: unknown): Promise<unknown> {
  const headers: Record<string, string> = {};
  const init: RequestInit = { method, headers };
  const t = token();
  if (t) headers.authorization = `Bearer ${t}`;
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    headers['content-type'] = 'application/json';
  }
  let response: Response;
  try {
    response = await fetch(`/api/v1${path}`, init);
  } catch (e) {
    throw new ApiError(0, `the console does not answer (${(e as Error).message})`);
  }
  const text = await response.text();
  if (response.status === 202) {
    // Accepted, not finished by the deadline: not the reply the path's type promises.
    const accepted = JSON.parse(text) as Schemas['Accepted'];
    throw new ApiError(202, accepted.message, null, accepted);
  }
  if (!response.ok) {
    let reason = text || response.statusText;
    try {
      const parsed = JSON.parse(text) as Partial<Schemas['ErrorBody']>;
      if (parsed.error) reason = parsed.error;
    } catch {
      // A plain-text reason is shown as it came.
    }
    if (response.status === 401) window.dispatchEvent(new CustomEvent('feedtrack:unauthorized', { detail: reason }));
    throw new ApiError(response.status, reason, retryAfterS(response.headers.get('retry-after'), Date.now()));
  }
  return text ? JSON.parse(text) : undefined;
}

// What the generated `paths` say about one operation. A path without an operation for a
// method has it as an optional `never` (so `undefined`).
type Method = 'get' | 'put' | 'post' | 'delete';
type PathsWith<M extends Method> = { [P in keyof paths]: paths[P][M] extends undefined ? never : P }[keyof paths];
type Op<P extends keyof paths, M extends Method> = NonNullable<paths[P][M]>;
type Success<O> = O extends { responses: infer R } ? R[Extract<keyof R, 200 | 201 | 204>] : never;
/** The JSON body of a success, `undefined` where the document gives none. */
type Reply<O> = Success<O> extends { content: { 'application/json': infer B } } ? B : undefined;
type JsonContent<R> = R extends { content: { 'application/json': infer B } } ? B : never;
type Body<O> = JsonContent<NonNullable<O extends { requestBody?: infer R } ? R : never>>;
type PathParams<O> = O extends { parameters: { path: infer A } } ? A : never;
type RequiredQuery<O> = O extends { parameters: { query: infer Q } } ? Q : never;
type OptionalQuery<O> = O extends { parameters: { query?: infer Q } } ? Q : never;
type Is<T> = [T] extends [never] ? false : true;
/** `{id}` and the like in the path, and the query string, as the document names them. */
type Params<O> = (Is<PathParams<O>> extends true ? { path: PathParams<O> } : { path?: never }) &
  (Is<RequiredQuery<O>> extends true ? { query: RequiredQuery<O> } : Is<OptionalQuery<O>> extends true ? { query?: OptionalQuery<O> } : { query?: never });
/** The parameters argument, required when the path has placeholders or a query it needs. */
type ParamsArg<O> = Is<PathParams<O> | RequiredQuery<O>> extends true ? [params: Params<O>] : [params?: Params<O>];

/** Paths whose GET succeeds without a JSON body the document describes. */
type NonJsonGets = { [P in PathsWith<'get'>]: Reply<Op<P, 'get'>> extends undefined ? P : never }[PathsWith<'get'>];
// Every GET but the file downloads answers JSON the document describes: a path whose
// answer loses its schema fails to compile here, naming it.
type Undescribed = Exclude<NonJsonGets, `${string}.csv` | `${string}.parquet`>;
const everyJsonGetDescribed: [Undescribed] extends [never] ? true : Undescribed = true;
void everyJsonGetDescribed;

function url(path: string, params?: { path?: unknown; query?: unknown }): string {
  let out = path.replace(/\{(\w+)\}/g, (_, name: string) => {
    const v = (params?.path as Record<string, string | number> | undefined)?.[name];
    if (v === undefined) throw new Error(`${path}: no value for {${name}}`);
    return encodeURIComponent(String(v));
  });
  const query = Object.entries((params?.query ?? {}) as Record<string, unknown>).filter(([, v]) => v !== undefined && v !== null);
  if (query.length) out += `?${query.map(([k, v]) => `${encodeURIComponent(k)}=${encodeURIComponent(String(v))}`).join('&')}`;
  return out;
}

// The casts below are the one place where JSON from the wire becomes a typed value: the
// document says what each path answers, and the snapshot test keeps the document the
// binary's.
export const api = {
  get: <P extends PathsWith<'get'>>(path: P, ...[params]: ParamsArg<Op<P, 'get'>>) => call('GET', url(path, params)) as Promise<Reply<Op<P, 'get'>>>,
  post: <P extends PathsWith<'post'>>(path: P, body?: Body<Op<P, 'post'>>, ...[params]: ParamsArg<Op<P, 'post'>>) =>
    call('POST', url(path, params), body ?? {}) as Promise<Reply<Op<P, 'post'>>>,
  put: <P extends PathsWith<'put'>>(path: P, body: Body<Op<P, 'put'>>, ...[params]: ParamsArg<Op<P, 'put'>>) =>
    call('PUT', url(path, params), body) as Promise<Reply<Op<P, 'put'>>>,
  del: <P extends PathsWith<'delete'>>(path: P, ...[params]: ParamsArg<Op<P, 'delete'>>) =>
    call('DELETE', url(path, params)) as Promise<Reply<Op<P, 'delete'>>>,
};

/** `GET /status` and the `status` part of every stream snapshot. */
export type Status = Schemas['StatusBody'];
export type Health = Schemas['Health'];

/** `GET /health`. Its 503 (the loop stalled, the recorder failing) carries the same body,
 * and the page must come up then above all, with the E-stop and the alarms. */
export async function fetchHealth(): Promise<Health> {
  let response: Response;
  try {
    response = await fetch('/api/v1/health');
  } catch (e) {
    throw new ApiError(0, `the console does not answer (${(e as Error).message})`);
  }
  if (response.status !== 200 && response.status !== 503) throw new ApiError(response.status, await response.text());
  return (await response.json()) as Health;
}
export type Session = Schemas['Session'];
export type AlarmView = Schemas['AlarmView'];
/** `GET /machine`: the machine as the control core resolved it from the profile. */
export type MachineDoc = Schemas['MachineView'];
/** `GET /workspace`: which source directions the machine can serve, and why not. */
export type WorkspaceMap = Schemas['WorkspaceMap'];
export type SeriesBody = Schemas['SeriesBody'];

/** One telemetry sample keyed by the columns of docs/TELEMETRY.md: numbers in their
 * units, `utc` ISO 8601 text, null unknown. */
export type Telemetry = Record<string, Schemas['TelemetryValue']>;

/** `GET /profile`: the loaded hardware profile, its TOML tables by name. */
export type Profile = Schemas['Profile'];

/** `GET /runs`, `GET /runs/{id}`: the stored runs, their summaries and events. */
export type RunsPage = Schemas['RunsPage'];
export type RunRecord = Schemas['RunRecord'];
export type RunDetail = Schemas['RunDetail'];
export type RunParameters = Schemas['RunParameters'];
export type Metrics = Schemas['Metrics'];
export type Stat = Schemas['Stat'];
/** Every tuned value: `PUT /gains`'s body, and what a run stores of the gains at its start. */
export type GainsSettings = Schemas['GainsSettings'];

/** A message of the stream (`GET /stream`, a WebSocket), tagged by `type`. */
export type StreamMessage = Schemas['StreamMessage'];
/** A stream event, tagged by `kind`: also what a run's event log stores as `details`. */
export type StreamEvent = Schemas['EventBody'];

export const getMachine = () => api.get('/machine');
/** About a second on the console's first request (it computes the map then). */
export const getWorkspace = () => api.get('/workspace');
