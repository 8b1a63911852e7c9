// A fixed-capacity window of samples, one Float64Array per column, allocated once.
//
// Each column holds twice the capacity: samples are appended at the end, and when the
// end is reached the newest `capacity` samples are copied to the front. The window is
// then always one contiguous `subarray`, which uPlot draws as it is — no array grows,
// nothing is copied per frame, and a copy happens once every `capacity` samples.

export class Ring {
  readonly columns: Float64Array[];
  private end = 0;

  constructor(
    readonly capacity: number,
    columnCount: number,
  ) {
    this.columns = Array.from({ length: columnCount }, () => new Float64Array(2 * capacity));
  }

  /** Samples in the window. */
  get length(): number {
    return Math.min(this.end, this.capacity);
  }

  /** Appends one sample: `values[i]` goes to column `i` (NaN for unknown). */
  push(values: ArrayLike<number>): void {
    if (this.end === 2 * this.capacity) {
      for (const c of this.columns) c.copyWithin(0, this.capacity, 2 * this.capacity);
      this.end = this.capacity;
    }
    for (let i = 0; i < this.columns.length; i++) this.columns[i][this.end] = values[i];
    this.end++;
  }

  /** The window of column `i`, oldest first (a view, not a copy). */
  view(i: number): Float64Array {
    return this.columns[i].subarray(this.end - this.length, this.end);
  }

  clear(): void {
    this.end = 0;
  }
}
