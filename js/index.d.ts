// Type declarations of the imu-selfcal package. Field names mirror the Rust structs
// (src/options.rs, src/calibration.rs) one to one; units are in each doc comment.
// No DOM or Node types are needed: the declarations type-check with `lib: ["es2022"]` alone.

/** Any array of numbers the constructors accept. */
export type NumberArray = Float64Array | Float32Array | ArrayLike<number>;

/** One sensor's vectors: interleaved `[x0, y0, z0, x1, …]`, or one array per axis. */
export type Vec3Input =
  | NumberArray
  | { x: NumberArray; y: NumberArray; z: NumberArray }
  | [NumberArray, NumberArray, NumberArray];

export type TimeUnit = 's' | 'ms' | 'us' | 'ns';
export type AccUnit = 'm/s^2' | 'g';
export type GyrUnit = 'rad/s' | 'deg/s';
export type MagUnit = 'uT' | 'mT' | 'nT' | 'T' | 'G' | 'mG';

/** Units of the input (converted to SI on the way in). */
export interface Units {
  /** Default `s`. */
  time?: TimeUnit;
  /** Default `m/s^2`. */
  acc?: AccUnit;
  /** Default `rad/s`. */
  gyr?: GyrUnit;
  /** Default `uT`. */
  mag?: MagUnit;
}

/** Arrays on one time base. */
export interface ArraysInput {
  /** Sample times, strictly increasing (unit: `units.time`, default s). */
  t: NumberArray;
  /** Specific force: reads +g upwards at rest (m/s² unless `units.acc`). */
  acc: Vec3Input;
  /** Angular rate (rad/s unless `units.gyr`). */
  gyr: Vec3Input;
  /** Magnetic field (µT unless `units.mag`); omit for a 6-DoF recording. */
  mag?: Vec3Input | null;
}

/** One sensor's samples with their own timestamps (as the Generic Sensor API delivers them). */
export interface StreamInput {
  /** Timestamps (unit: `timeUnit` of the stream or of the input; default s). */
  t: NumberArray;
  /** The vectors; alternatively give `x`, `y`, `z` arrays on the stream itself. */
  values?: Vec3Input;
  x?: NumberArray;
  y?: NumberArray;
  z?: NumberArray;
  /** Overrides the input's `timeUnit` for this stream. */
  timeUnit?: TimeUnit;
}

/** One stream per sensor, resampled (linear interpolation) onto one uniform time base. */
export interface StreamsInput {
  acc: StreamInput;
  gyr: StreamInput;
  mag?: StreamInput | null;
  /**
   * Rate of the uniform time base (Hz); default the gyroscope's median rate. No sample is made in
   * a gap of the accelerometer or gyroscope (the base keeps it: `GAP`), and a magnetometer
   * without values for over 1 s is left out (`RESAMPLED` warnings say what was left out).
   */
  rateHz?: number;
  /** Unit of every stream's `t` (default `s`; the Generic Sensor API's timestamps are `ms`). */
  timeUnit?: TimeUnit;
  /** Units of the values (time unit: `timeUnit`). */
  units?: Omit<Units, 'time'>;
}

/** The subset of a `DeviceMotionEvent` that is read. */
export interface DeviceMotionLike {
  /** Event time (ms, DOMHighResTimeStamp). */
  timeStamp?: number;
  /** Interval between events (ms). Used when `timeStamp` is not strictly increasing. */
  interval?: number | null;
  /**
   * Acceleration including gravity (m/s²). W3C convention: flat, screen up, z ≈ +9.81 — the
   * library's convention (specific force). Older iOS Safari reports the opposite sign: pass
   * `accelerationSign: -1`.
   */
  accelerationIncludingGravity?: { x: number | null; y: number | null; z: number | null } | null;
  /** deg/s: `alpha` about the device z axis, `beta` about x, `gamma` about y. */
  rotationRate?: { alpha: number | null; beta: number | null; gamma: number | null } | null;
}

export interface DeviceMotionOptions {
  /** 1 (W3C convention, default) or -1 (sign-inverted browsers). */
  accelerationSign?: 1 | -1;
  /** Default `deg/s` (the specification); `rad/s` for old browsers that reported rad/s. */
  rotationRateUnit?: 'deg/s' | 'rad/s';
  /** Resample onto a uniform base at this rate (Hz); events are often irregular. */
  rateHz?: number;
  /** A Generic Sensor `Magnetometer` stream to add (t in ms on the events' clock, values in µT). */
  mag?: StreamInput;
}

/** Numbers where a value may be missing (null, or NaN in a typed array). */
export type NullableNumberArray = NumberArray | ArrayLike<number | null>;

/**
 * DeviceMotion data packed in arrays, one entry (three for the vectors) per event. An event
 * whose acceleration or rotation rate lacks a value (null, or NaN) is dropped: the recording's
 * warnings say how many (`EVENTS_DROPPED`), and errors still number the events as given. When
 * no event has a rotation rate (a device without a gyroscope) or none an acceleration, it is a
 * `NO_SENSORS` error.
 */
export interface DeviceMotionArrays extends DeviceMotionOptions {
  /** ms */
  timeStamp?: NullableNumberArray;
  /** ms */
  interval?: NullableNumberArray;
  /** Interleaved accelerationIncludingGravity (m/s²). */
  acc: NullableNumberArray;
  /** Interleaved `[alpha, beta, gamma]` (deg/s). */
  rotationRate: NullableNumberArray;
}

/**
 * The code of a warning: every one the library emits (those of the Rust sources, `code: "…"`,
 * and the JS-only `EVENTS_DROPPED`; a test checks this list against them).
 * Of the recording: `GAP` (the time base has gaps), `RESAMPLED` (streams put on one uniform time
 * base), `MAG_MAGNITUDE` (the field is far above the earth's: milligauss?), `MAG_CONSTANT` (the
 * magnetometer never changes; not used), `MAG_STUCK` (it repeats one value for seconds: those
 * stretches are not used), `MAG_SPIKES` (it jumps away from its neighbours and back: those samples
 * are not used), `SENSOR_CONSTANT` (a stuck sensor), `SATURATION` (an
 * axis clipped at the sensor's range), `EVENTS_DROPPED` (DeviceMotion events without a value,
 * dropped). Of the calibration: `NO_REST`, `ONE_POSE`, `LOW_RATE`, `LOOP_CLOSURE_SKIPPED`,
 * `LOOP_CLOSURE_REJECTED` (the motion contradicts a declared closure: not applied),
 * `GYRO_BIAS_WANDER`, `ACC_BIAS_WANDER`, `ORIENTATION_DRIFT`, `MAG_INCONSISTENT`, `MAG_REJECTED`,
 * `MAG_AXES`, `FIELD_NOT_EARTH`, `PRIOR_CONFLICT` (see `Summary.warnings`). Of `apply`, and of `calibrate`'s `corrected`:
 * `MAG_NOT_CALIBRATED` (the calibration did not estimate the magnetometer, which is passed
 * through by its prior values). Of `apply`: `CALIBRATION_WARNINGS` (the calibration applied was made
 * with warnings).
 */
export type WarningCode =
  | 'GAP'
  | 'RESAMPLED'
  | 'MAG_MAGNITUDE'
  | 'MAG_CONSTANT'
  | 'MAG_STUCK'
  | 'MAG_SPIKES'
  | 'SENSOR_CONSTANT'
  | 'SATURATION'
  | 'EVENTS_DROPPED'
  | 'NO_REST'
  | 'ONE_POSE'
  | 'LOW_RATE'
  | 'LOOP_CLOSURE_SKIPPED'
  | 'LOOP_CLOSURE_REJECTED'
  | 'GYRO_BIAS_WANDER'
  | 'ACC_BIAS_WANDER'
  | 'ORIENTATION_DRIFT'
  | 'MAG_INCONSISTENT'
  | 'MAG_REJECTED'
  | 'MAG_AXES'
  | 'FIELD_NOT_EARTH'
  | 'PRIOR_CONFLICT'
  | 'MAG_NOT_CALIBRATED'
  | 'CALIBRATION_WARNINGS';

/** A non-fatal finding (resampling, gaps, stuck sensor, …). */
export interface Warning {
  code: WarningCode;
  message: string;
  /** 0-based sample index, when it concerns one sample. */
  sample?: number;
}

/** Plain recording data (what crosses to a Web Worker). */
export interface RecordingData {
  /** s, strictly increasing. */
  t: Float64Array;
  /** m/s², interleaved x,y,z (3 per sample). */
  acc: Float64Array;
  /** rad/s, interleaved. */
  gyr: Float64Array;
  /** µT, interleaved; null when 6-DoF. */
  mag: Float64Array | null;
  warnings: Warning[];
}

/** A JSON-parsed typed array: `{"0": v0, "1": v1, …}`. */
export type IndexedNumbers = { readonly [index: string]: number };

/** Plain recording data as `Recording.fromData` also accepts it (arrays, or parsed from JSON). */
export interface RecordingDataInput {
  /** s, strictly increasing. */
  t: NumberArray | IndexedNumbers;
  /** m/s², interleaved. */
  acc: NumberArray | IndexedNumbers;
  /** rad/s, interleaved. */
  gyr: NumberArray | IndexedNumbers;
  /** µT, interleaved; null or omitted when 6-DoF. */
  mag?: NumberArray | IndexedNumbers | null;
  warnings?: Warning[];
}

/**
 * What `recordSensors(...).stop()` returns: everything recorded, as it came (a DeviceMotion
 * event without a rotation rate is kept, its values NaN; `Recording.fromCapture` drops it).
 * `warnings` say what the recording lacked (e.g. how many events had no value, or that none had a
 * rotation rate: no gyroscope).
 */
export type SensorCapture =
  | { source: 'generic-sensor'; streams: StreamsInput; warnings: string[] }
  | { source: 'devicemotion'; deviceMotion: DeviceMotionArrays; warnings: string[] };

/** A validated recording on one uniform time base, in SI units. */
export declare class Recording implements RecordingData {
  private constructor(data: RecordingData);
  t: Float64Array;
  acc: Float64Array;
  gyr: Float64Array;
  mag: Float64Array | null;
  warnings: Warning[];
  /** A null among the numbers is a `NON_FINITE` error naming its sample and place. */
  static fromArrays(input: ArraysInput, units?: Units): Recording;
  static fromStreams(input: StreamsInput): Recording;
  /**
   * From DeviceMotion events. An event without a value (`rotationRate: null`, which Chrome
   * often sends first, or a null member) is dropped and counted in an `EVENTS_DROPPED` warning
   * (`recording.warnings`); errors number the events as given. No event with a rotation rate:
   * `NO_SENSORS` (the device has no gyroscope); none with an acceleration: `NO_SENSORS` too.
   */
  static fromDeviceMotion(events: readonly DeviceMotionLike[], options?: DeviceMotionOptions): Recording;
  /** As `fromDeviceMotion`, from arrays (a null or NaN is a missing value). */
  static fromDeviceMotionArrays(input: DeviceMotionArrays): Recording;
  /** From `recordSensors(...).stop()`; as `fromDeviceMotion` for a DeviceMotion capture. */
  static fromCapture(capture: SensorCapture): Recording;
  /**
   * Re-validate plain data (e.g. from a worker, or `JSON.parse(JSON.stringify(rec.toData()))`).
   * Float64Arrays are kept; arrays of numbers and JSON's form of a typed array are converted.
   */
  static fromData(data: RecordingData | RecordingDataInput): Recording;
  /** Number of samples. */
  readonly length: number;
  /** s */
  readonly duration: number;
  /** Median sampling rate (Hz). */
  readonly rateHz: number;
  readonly hasMag: boolean;
  /** The generic CSV format. */
  toCsv(): string;
  toData(): RecordingData;
}

// ---------------------------------------------------------------- options (src/options.rs)

/** White-noise standard deviations per sample; omitted = estimated from the rest periods. */
export interface NoiseOptions {
  /** Accelerometer noise per sample (m/s²; 1e-7 to 10). */
  acc?: number | null;
  /** Gyroscope noise per sample (rad/s; 1e-8 to 1). */
  gyr?: number | null;
  /** Magnetometer noise per sample (µT; 1e-5 to 100). */
  mag?: number | null;
}

/**
 * Slowly varying sensor errors that white noise does not describe (in-run bias instability):
 * the noise floor of the long-window factors (levelling, zero-velocity updates, loop closures).
 * Over 30 s a gyro bias wander of 5e-5 rad/s tilts the frame by about 0.09°.
 */
export interface InstabilityOptions {
  /**
   * Gyroscope bias instability (rad/s, 1σ over a window; > 0). Default 5e-5. Raised to the change
   * the rests show when that is larger (`GYRO_BIAS_WANDER` when significant).
   */
  gyr_bias?: number;
  /**
   * Accelerometer bias instability (m/s², 1σ over a window; > 0). Default 0.002. Raised to the
   * change the rests show along gravity when that is larger (`ACC_BIAS_WANDER` when significant).
   */
  acc_bias?: number;
}

/** Rest (quasi-static) period detector, SHOE-style on variances. */
export interface RestOptions {
  /** Sliding window length (s; up to 10). Default 0.25. */
  window_s?: number;
  /** Minimum duration of a rest period (s; up to 3600). Default 0.5. */
  min_duration_s?: number;
  /** Largest accelerometer std inside a window at rest, per axis (m/s²). Default 0.06. */
  acc_std_max?: number;
  /** Largest gyroscope std inside a window at rest, per axis (rad/s). Default 0.012. */
  gyr_std_max?: number;
  /** Loose gate |‖f‖ − g| at rest (m/s²). Default 1.0. */
  acc_magnitude_gate?: number;
  /** Loose gate on the gyro magnitude at rest (rad/s). Default 0.15. */
  gyr_magnitude_gate?: number;
}

/**
 * Prior standard deviations per parameter block (the L2 regularisation): the error ranges of
 * consumer MEMS, what is known of the device class before the recording says more.
 */
export interface PriorSigmas {
  /** Accelerometer bias (m/s², up to 10). Default 0.2. */
  b_a?: number;
  /** Accelerometer scale factor (1, up to 1). Default 0.02. */
  s_a?: number;
  /** Accelerometer non-orthogonality (rad, up to 1). Default 0.01. */
  n_a?: number;
  /** Gyroscope bias (rad/s, up to 1). Default 0.02. */
  b_g?: number;
  /** Gyroscope scale factor (1, up to 1). Default 0.02. */
  s_g?: number;
  /** Gyroscope non-orthogonality (rad, up to 1). Default 0.01. */
  n_g?: number;
  /** Gyroscope g-sensitivity (rad/s per m/s², up to 0.05). Default 0.0005. */
  G_g?: number;
  /** Gyroscope-to-accelerometer misalignment (rad, up to 1). Default 0.01. */
  r_g?: number;
  /** Magnetometer soft iron (1, up to 1). Default 0.1. */
  D_m?: number;
  /** Magnetometer hard iron (µT, up to 1000). Default 50. */
  o_m?: number;
}

/** Which blocks are estimated; a block not estimated stays at its prior. All default true. */
export interface EstimateBlocks {
  b_a?: boolean;
  s_a?: boolean;
  n_a?: boolean;
  b_g?: boolean;
  s_g?: boolean;
  n_g?: boolean;
  G_g?: boolean;
  r_g?: boolean;
  D_m?: boolean;
  o_m?: boolean;
}

/** A user-declared coordinate update: same place at `t_a` (in a rest period) and `t_b`. */
export interface LoopClosure {
  /** Time of the first visit (s). */
  t_a: number;
  /** Time of the return (s). */
  t_b: number;
  /** Agreement of the two places (m, 1σ per axis); default `cupt_sigma_m`. */
  sigma_m?: number | null;
}

/** GLRT for gradual magnetic disturbances. */
export interface GlrtOptions {
  /** Sliding window (s). Default 1.0. */
  window_s?: number;
  /** False-alarm probability of the χ² test per window, in (0, 0.5). Default 0.001. */
  p_value?: number;
  /** Maximum number of re-adjustment rounds. Default 3. */
  max_rounds?: number;
  /** Largest change (deg) of the angle between field and gravity across a window while quasi-static. Default 2. */
  dip_tolerance_deg?: number;
  /** Largest relative change of the field magnitude across a window (a turning field betrays itself by it). Default 0.04. */
  magnitude_tolerance?: number;
}

/**
 * All calibration options; every field is optional (missing = default). A field the library
 * does not know — a misspelling such as `gravty` — is an `INVALID_OPTIONS` error naming its path
 * and the nearest valid name, never silently ignored (so is one in a place, import options, a
 * GeoJSON origin, units, streams, DeviceMotion input, or simulate / evaluate options).
 */
export interface CalibrationOptions {
  /** Local gravity (m/s², 9.7–9.9). Default 9.80665. */
  gravity?: number;
  /** Noise levels; missing ones are estimated from the rest periods. */
  noise?: NoiseOptions;
  /** Bias instability, the noise of the long-window factors. */
  instability?: InstabilityOptions;
  /** Rest detector. */
  rest?: RestOptions;
  /**
   * Spans of the relative magnetic updates (s; each from 0.00025 to 10, and shorter than the
   * recording; at least one while the magnetometer is used). Default [0.01, 0.1].
   */
  mag_spans_s?: number[];
  /** Use the magnetometer at all (false = 6-DoF calibration). Default true. */
  use_magnetometer?: boolean;
  /** Robust weights (Huber/Tukey) and GLRT; false = plain least squares. Default true. */
  robust?: boolean;
  /** Huber threshold (standardised residual; 0.1 up to `tukey_c`). Default 1.345. */
  huber_k?: number;
  /** Tukey threshold (standardised residual; 2 to 100). Default 4.685. */
  tukey_c?: number;
  /**
   * The Huber warm-up before Tukey: at most this many iterations of the magnetometer stage
   * (its blocks alone under Huber, the gyro held at the rests' calibration; plain least squares
   * with `robust: false`) before the full adjustment puts the magnetometer under Tukey. 1–1000
   * (and at most `max_iterations`). Default 15.
   */
  huber_warmup_iterations?: number;
  /** Maximum Gauss–Newton/LM iterations per GLRT round (1–1000). Default 30. */
  max_iterations?: number;
  /** Stop when the relative cost change falls below this. Default 1e-5. */
  cost_tolerance?: number;
  /**
   * Stop, too, when the cost (Σρ(u) over the standardised residuals) falls by less than this
   * and the quadratic model predicted so: in that last step no parameter moved by more than
   * √(2·this) of its σ (0.045 σ at the default). It decides where the cost is small (the rest
   * factors alone, 6-DoF, the inertial-only reference stage). ≥ 0; 0 = the relative tolerance
   * alone. Default 1e-3.
   */
  absolute_cost_tolerance?: number;
  /** Stop when the largest step, in prior sigmas, falls below this. Default 1e-4. */
  step_tolerance?: number;
  /**
   * An LM trial predicted to converge (decrease below either cost tolerance) keeps the
   * previous normal matrix and accumulates the gradient only (half a pass); its covariance is
   * then one small step old. false = accumulate it in every pass. Default true.
   */
  reuse_normal_matrix?: boolean;
  glrt?: GlrtOptions;
  /** Per block; they also hold with `prior` (whose own σ are not used). */
  prior_sigma?: PriorSigmas;
  /**
   * Prior mean: a previous calibration — its object (`result.calibration`,
   * `parseCalibration(text)`) or its JSON text (`result.calibrationJson`, a calibration.json) —
   * else zero. Only its 42 values (`model.x`) are used, as the prior mean: its posterior σ
   * (`sigma`, `parameters[].sigma`), its gravity and noise are not. How far the new calibration
   * may move from it is `prior_sigma`, one σ per block, as without a prior (narrow them to
   * trust the previous calibration more).
   */
  prior?: Calibration | string | null;
  estimate?: EstimateBlocks;
  loop_closures?: LoopClosure[];
  /** The recording ends where it started (loop closure first rest → last rest). Default false. */
  returns_to_start?: boolean;
  /** Default σ of a loop closure (m, per axis). Default 0.10. */
  cupt_sigma_m?: number;
  /**
   * How much the field's direction may differ between the places of two consecutive rest
   * periods (rad): the noise floor of the rest-to-rest magnetic factor, which widens itself by
   * the dip difference it sees (rests more than 10 % or 0.1 rad apart are not compared).
   * Default 0.01.
   */
  rest_mag_tolerance?: number;
  /** Block-average faster recordings to about this rate for the adjustment (Hz); 0 = never, else 20–4000. Default 100. */
  solver_rate_hz?: number;
  /**
   * The earth's field where the recording was made, as a geomagnetic model gives it
   * (`earthFieldAt`): the heading is then referred to the first quiet rest whose field matches
   * it, and reported `local` (with a `FIELD_NOT_EARTH` warning) when none does. null (default):
   * not checked.
   */
  earth_field?: EarthField | null;
}

/** Where and when a recording was made. */
export interface Place {
  /** WGS 84 latitude (deg, north positive). */
  lat_deg: number;
  /** WGS 84 longitude (deg, east positive). */
  lon_deg: number;
  /** Height above the WGS 84 ellipsoid (m). Default 0. */
  height_m?: number;
  /** `YYYY-MM-DD`. */
  date: string;
}

/** The World Magnetic Model's field at a place, with the model's 1σ uncertainties, and the normal gravity there. */
export interface ModelField {
  /** Total intensity F (µT). */
  magnitude_ut: number;
  /** Inclination I (deg, positive below the horizon). */
  inclination_deg: number;
  /** Declination D (deg, east of true north positive). */
  declination_deg: number;
  magnitude_sigma_ut: number;
  inclination_sigma_deg: number;
  declination_sigma_deg: number;
  /** WGS 84 normal gravity there (m/s²): for `options.gravity` (local anomalies < 5e-4). */
  normal_gravity_mps2: number;
}

/** The earth's magnetic field at the place of a recording. */
export interface EarthField {
  /** Total intensity F (µT, 15–80). */
  magnitude_ut: number;
  /** Inclination I (deg, positive below the horizon: the northern hemisphere). */
  inclination_deg: number;
  /**
   * How far the calibrated field's magnitude may differ, relative (positive, up to 1). Default
   * 0.2 (the magnetometer's common scale factor is not observable from rotations and stays at
   * its prior).
   */
  magnitude_tolerance?: number;
  /** How far its inclination may differ (deg; positive, up to 90). Default 2. */
  inclination_tolerance_deg?: number;
}

/** Every option filled in (what `defaultOptions()` and `validateOptions()` return). */
export type FullCalibrationOptions = Required<
  Omit<CalibrationOptions, 'noise' | 'instability' | 'rest' | 'glrt' | 'prior_sigma' | 'estimate' | 'prior'>
> & {
  noise: NoiseOptions;
  instability: Required<InstabilityOptions>;
  rest: Required<RestOptions>;
  glrt: Required<GlrtOptions>;
  prior_sigma: Required<PriorSigmas>;
  estimate: Required<EstimateBlocks>;
  prior: Calibration | null;
};

// ---------------------------------------------------------------- results (src/calibration.rs)

/**
 * The names of the 42 parameters, in order (src/params.rs `param_names`): vectors `.x .y .z`,
 * non-orthogonalities `.yx .zx .zy`, 3×3 matrices row-major `.xx … .zz`.
 */
export type ParameterName =
  | 'b_a.x' | 'b_a.y' | 'b_a.z'
  | 's_a.x' | 's_a.y' | 's_a.z'
  | 'n_a.yx' | 'n_a.zx' | 'n_a.zy'
  | 'b_g.x' | 'b_g.y' | 'b_g.z'
  | 's_g.x' | 's_g.y' | 's_g.z'
  | 'n_g.yx' | 'n_g.zx' | 'n_g.zy'
  | 'G_g.xx' | 'G_g.xy' | 'G_g.xz' | 'G_g.yx' | 'G_g.yy' | 'G_g.yz' | 'G_g.zx' | 'G_g.zy' | 'G_g.zz'
  | 'r_g.x' | 'r_g.y' | 'r_g.z'
  | 'D_m.xx' | 'D_m.xy' | 'D_m.xz' | 'D_m.yx' | 'D_m.yy' | 'D_m.yz' | 'D_m.zx' | 'D_m.zy' | 'D_m.zz'
  | 'o_m.x' | 'o_m.y' | 'o_m.z';

/** The units of the parameter blocks (src/params.rs `BLOCKS`); `1` = dimensionless. */
export type ParameterUnit = 'm/s^2' | '1' | 'rad' | 'rad/s' | 'rad/s per m/s^2' | 'uT';

/** One of the 42 parameters as reported to the user. */
export interface ParameterReport {
  /** e.g. `b_g.z`. */
  name: ParameterName;
  /** Block name, e.g. `b_g`. */
  block: BlockName;
  /** Unit of `value` and `sigma`. */
  unit: ParameterUnit;
  value: number;
  /** Posterior standard deviation (1σ). */
  sigma: number;
  /** Prior standard deviation. */
  prior_sigma: number;
  /** The motion excited this parameter (posterior σ / prior σ ≤ 0.9). */
  observable: boolean;
  /** Part of the adjustment (false: held at its prior). */
  estimated: boolean;
}

/** Noise levels (per sample) that the adjustment used. */
export interface NoiseLevels {
  /** m/s² */
  acc: number;
  /** rad/s */
  gyr: number;
  /** µT */
  mag: number;
  /** Estimated from the rest periods (else given by the user). */
  estimated: boolean;
}

/** The 42-parameter sensor model (serialised form of `SensorModel`). */
export interface SensorModel {
  /** The 42 parameters in the order of `parameterInfo()` (blocks b_a … o_m); the hard iron in µT. */
  x: number[];
}

/** The 10 parameter blocks (src/params.rs `BLOCKS`), in parameter order. */
export type BlockName = 'b_a' | 's_a' | 'n_a' | 'b_g' | 's_g' | 'n_g' | 'G_g' | 'r_g' | 'D_m' | 'o_m';

/** A saved calibration (the calibration JSON, parsed). */
export interface Calibration {
  /** Format version (1). */
  version: number;
  /** The 42 parameters in X order; the hard iron in µT. */
  model: SensorModel;
  /** Posterior standard deviation (1σ, the square root of the covariance diagonal) per parameter, in the units of `model`; the prior σ where not estimated. */
  sigma: number[];
  parameters: ParameterReport[];
  /** Local gravity assumed (m/s²). */
  gravity: number;
  /** Field magnitude used to normalise the magnetometer (µT); 0 when 6-DoF. */
  mag_reference_ut: number;
  noise: NoiseLevels;
  /**
   * The adjustment's warnings that qualify this calibration (codes `PRIOR_CONFLICT`, `ONE_POSE`,
   * `MAG_INCONSISTENT`, `MAG_REJECTED`, `MAG_AXES`, `GYRO_BIAS_WANDER`, `ACC_BIAS_WANDER`,
   * `ORIENTATION_DRIFT`, `NO_REST`, `LOW_RATE`, `SATURATION`, `SENSOR_CONSTANT`): `apply` repeats
   * them as one `CALIBRATION_WARNINGS` warning
   * on every recording it corrects. Absent when there were none, and in files written before.
   */
  warnings?: Warning[];
  /** The recording it was made from (absent in files written before). */
  source?: CalibrationSource;
}

/** What a calibration was made from. */
export interface CalibrationSource {
  samples: number;
  /** s */
  duration_s: number;
  /** Median sampling rate (Hz). */
  rate_hz: number;
  rest_periods: number;
  /** It had a magnetometer that the adjustment took in (the result may still leave it out:
   * `MAG_INCONSISTENT`, `MAG_REJECTED`; the parameters say what was estimated). */
  magnetometer: boolean;
}

/**
 * Why the adjustment stopped: the cost change fell below `cost_tolerance` of the cost, or (as
 * predicted) below `absolute_cost_tolerance`; the largest step below `step_tolerance`; no step
 * decreased the cost any more; or `max_iterations` ran out.
 */
export type Termination = 'converged (cost)' | 'converged (step)' | 'converged (no decrease)' | 'max iterations';

/** What a trajectory's heading is referred to (see `Trajectory.heading`). */
export type Heading = 'absolute' | 'local' | 'relative';

/** The constraint types of the adjustment (src/factors), as `Summary.factor_counts` names them. */
export type FactorKind = 'gravity' | 'zero_rate' | 'rel_mag' | 'levelling' | 'zupt' | 'cupt' | 'rest_mag';

/** What the solver did. */
export interface Summary {
  iterations: number;
  initial_cost: number;
  final_cost: number;
  termination: Termination;
  /** Streaming passes over the recording (each O(N)): cost evaluations and linearisations. */
  passes: number;
  /** Of those, the linearisations that kept the previous normal matrix (gradient only). */
  gradient_only_passes: number;
  /** Wall time of the adjustment (ms). */
  time_ms: number;
  /** Samples of the input. */
  samples: number;
  /** Samples the adjustment used (after block averaging). */
  solver_samples: number;
  /** Number of constraints of each type (a type the recording gave none of is absent). */
  factor_counts: Partial<Record<FactorKind, number>>;
  /** Share of each constraint type with a robust weight below 0.5 at the end. */
  downweighted_fraction: Partial<Record<FactorKind, number>>;
  rest_periods: number;
  disturbed_spans: number;
  glrt_rounds: number;
  /**
   * How far the calibration's uncertainty lets the integrated orientation drift (deg, 1σ): the
   * largest over the stretches of motion between rests, from the parameters' covariance carried
   * through the recording's motion (`ORIENTATION_DRIFT` above 10°). `null` without motion.
   */
  orientation_drift_deg: number | null;
  /**
   * The recording's own warnings and the calibration's: `NO_REST`, `ONE_POSE` (every rest in one
   * pose — rest the device on other faces too for a better calibration), `LOW_RATE`,
   * `LOOP_CLOSURE_SKIPPED`, `GYRO_BIAS_WANDER`, `ACC_BIAS_WANDER` (a bias that changes between
   * rests: the constraints between them were widened), `ORIENTATION_DRIFT` (the gyro is poorly
   * determined: the orientation between rests may be as far off as `orientation_drift_deg`),
   * `MAG_INCONSISTENT`, `MAG_REJECTED` (most magnetic
   * updates disagree with the gyro: spikes, a swapped axis; the gyro is calibrated without the
   * magnetometer, which is not calibrated and gives no heading: it is relative),
   * `MAG_AXES` (the magnetometer's axes, as written, do not turn with the gyro's but another
   * reading of them does, which the message names: it is left out, and the heading is relative),
   * `FIELD_NOT_EARTH`,
   * `PRIOR_CONFLICT` (the data do not fit the sensor model — swapped axes, wrong units — and the
   * calibration is not to be trusted).
   */
  warnings: Warning[];
}

/** A detected span (sample indices at the input rate, end exclusive; times in s). */
export interface Span {
  start: number;
  end: number;
  t_start: number;
  t_end: number;
}

/**
 * The navigation solution, one entry per input sample: the state at the sample's time stamp,
 * after that sample (a sample is the sensor's output for the interval that ends at its stamp,
 * as IMUs, phones and DeviceMotion report).
 */
export interface Trajectory {
  /** s */
  t: Float64Array;
  /** Orientation `q_ns` of the sensor frame w.r.t. ENU, Hamilton, 4 per sample `[w, x, y, z]`. */
  q: Float64Array;
  /** Position (m, ENU), interleaved. */
  p: Float64Array;
  /** Velocity (m/s, ENU), interleaved. */
  v: Float64Array;
  /** 1 where the sample is in a rest period. */
  rest: Uint8Array;
  /**
   * Magnetometer weight in [0, 1]: the robust (Tukey) weight of the sample's shortest relative
   * magnetic update, 0 where disturbed or absent. In a homogeneous field noise alone keeps it
   * near 1 − 6/c² + 15/c⁴ (0.76 at the default `tukey_c`), not at 1; without robust weights it is 1.
   */
  magWeight: Float64Array;
  /**
   * What the heading is referred to: `absolute` = magnetic north, taken as the direction of the
   * field at `headingReference` (checked against `options.earth_field` when given); `local` = that
   * field is not the earth's (it differs from the declared earth field, or its magnitude is
   * outside 20–70 µT): consistent over the recording, but its zero is not magnetic north;
   * `relative` = no magnetometer heading (none, left out as `MAG_AXES`, or rejected as
   * `MAG_REJECTED`): the heading at the start is 0.
   */
  heading: Heading;
  /** The field the magnetic heading is measured against; null without a magnetometer heading
   * (`heading` is `relative`). */
  headingReference: HeadingReference | null;
}

/**
 * The calibrated field of the first quiet rest period (≥ 80 % of its field samples kept by the
 * adjustment; the first second of data when there is none), or with `options.earth_field` the
 * first quiet rest whose field matches it.
 */
export interface HeadingReference {
  /** Where it was measured (s). */
  t_start: number;
  t_end: number;
  /** Magnitude (µT, calibrated). */
  magnitude_ut: number;
  /** Inclination (deg, positive below the horizon). */
  inclination_deg: number;
  /**
   * true: it matches the declared earth field; false: it does not, or its magnitude is outside
   * any earth field's (20–70 µT); null: not checked (no earth field declared).
   */
  is_earth_field: boolean | null;
}

/** What `calibrate` and `calibrateInWorker` both return; they differ in `corrected` only. */
export interface CalibrationResultBase {
  calibration: Calibration;
  /** The calibration as JSON text (for `apply` or `options.prior`). */
  calibrationJson: string;
  /** Same as `calibration.parameters`. */
  parameters: ParameterReport[];
  summary: Summary;
  /**
   * The corrected signals (same samples as the input); its warnings hold `MAG_NOT_CALIBRATED`
   * when the magnetometer was not estimated (its field is then not calibrated).
   */
  corrected: Recording | RecordingData;
  trajectory: Trajectory;
  restPeriods: Span[];
  disturbedSpans: Span[];
}

/** Everything `calibrate` returns (plain data but `corrected`, a `Recording`). */
export interface CalibrationResult extends CalibrationResultBase {
  /** The corrected signals (same samples as the input). */
  corrected: Recording;
}

/**
 * What `calibrateInWorker` resolves to: `corrected` is the plain data that crossed from the
 * worker (`Recording.fromData(result.corrected)` makes it a `Recording`). Every function that
 * takes a `CalibrationResult` or a `Recording` takes this and its `corrected` too.
 */
export interface WorkerCalibrationResult extends CalibrationResultBase {
  corrected: RecordingData;
}

/**
 * A stage of the calibration as progress reports it: `detect` (rest periods, noise), `solve`
 * (the adjustment, again after each GLRT round, and the inertial-only solve run again when the
 * magnetometer's consistency test fails, so `solve` may follow `glrt`), `glrt` (a magnetic
 * disturbance round), `navigate` (the trajectory), `done` (last). `fraction` never goes back.
 */
export type Stage = 'detect' | 'solve' | 'glrt' | 'navigate' | 'done';

/** Progress report. */
export interface Progress {
  stage: Stage;
  iteration: number;
  cost: number;
  /** Rough overall completion in [0, 1]. */
  fraction: number;
}

/** Return `false` to cancel (the call then throws code `CANCELLED`). */
export type ProgressCallback = (progress: Progress) => boolean | void;

// ---------------------------------------------------------------- simulator, import, metrics

export interface SimulateOptions {
  /** Random seed (non-negative integer). Default 1. */
  seed?: number;
  /** Length of the motion part between the two 5-s rests (s). Default: the scenario's (walks 60, phone 20). */
  duration?: number;
  /** Sampling rate (Hz). Default 100. */
  rate?: number;
  /** Draw the true 42 parameters (default true); false: a perfect sensor. */
  errors?: boolean;
  /** Add white noise (default true). */
  noise?: boolean;
  /** Simulate a magnetometer (default true). */
  withMag?: boolean;
  /** Local gravity (m/s²). */
  gravity?: number;
  /** Add a strong magnetic dipole near the path. */
  strongDipole?: boolean;
  /**
   * Extra rest poses before the scenario (0–4, default 0): the device rests 5 s in its start
   * pose, then 5 s on each of up to four other faces (2-s turns in place), then the scenario
   * follows at `truth.scenarioStartS`. What a recording made for calibration can start with.
   */
  extraRestPoses?: number;
}

export interface NamedParameter {
  name: ParameterName;
  block: BlockName;
  unit: ParameterUnit;
  value: number;
}

/**
 * The simulation's truth, for `evaluate(..., {truth})`. The CLI's `<stem>.truth.json` holds its
 * parameters and the settings to simulate it again (`evaluate --truth` does that).
 */
export interface SimulationTruth {
  /** The true 42 parameters with names and units. */
  parameters: NamedParameter[];
  model: SensorModel;
  /** True specific force in the sensor frame (m/s², interleaved). */
  specificForce: Float64Array;
  /** True angular rate in the sensor frame (rad/s, interleaved). */
  angularRate: Float64Array;
  /** True velocity (m/s, ENU, interleaved). */
  velocity: Float64Array;
  /** Where the scenario starts (s): after the extra rest poses, 0 without them. */
  scenarioStartS: number;
  /**
   * The simulated place's undisturbed earth field, as a geomagnetic model would give it (for
   * `options.earth_field`), with the default tolerances.
   */
  earthField: Required<EarthField>;
}

/** The simulated scenarios of the paper (`scenarios()`). */
export type Scenario = 'torso_walk' | 'phone_check' | 'wrist_walk';

export interface Simulation {
  scenario: Scenario;
  recording: Recording;
  /** The truth in the reference CSV format (`t_s,qw,qx,qy,qz,pos_x_m,pos_y_m,pos_z_m,movement`). */
  refCsv: string;
  truth: SimulationTruth;
}

export type Format = 'generic_csv' | 'sensor_logger' | 'phyphox' | 'json';

/** A column by header name (case-insensitive) or 0-based index. */
export type ColumnRef = string | number;

/** Explicit columns and units for the generic CSV reader (overrides header detection). */
export interface ColumnMapping {
  t?: ColumnRef | null;
  acc_x?: ColumnRef | null;
  acc_y?: ColumnRef | null;
  acc_z?: ColumnRef | null;
  gyr_x?: ColumnRef | null;
  gyr_y?: ColumnRef | null;
  gyr_z?: ColumnRef | null;
  mag_x?: ColumnRef | null;
  mag_y?: ColumnRef | null;
  mag_z?: ColumnRef | null;
  /** `s` | `ms` | `us` | `ns` */
  time_unit?: string | null;
  /** `mps2` | `g` */
  acc_unit?: string | null;
  /** `radps` | `dps` */
  gyr_unit?: string | null;
  /** `uT` | `mT` | `nT` | `T` | `G` | `mG` */
  mag_unit?: string | null;
}

export interface ImportOptions {
  /** Omitted: detected from the content. */
  format?: Format | 'csv';
  mapping?: ColumnMapping;
  /** Resample onto a uniform time base at this rate (Hz). */
  resample_hz?: number;
  /** Fix what the physics checks find (units, gyro scale/axes, quantised time stamps). Default true. */
  auto_fix?: boolean;
  /**
   * Drop the rows of a single-table CSV whose accelerometer or gyroscope cells are empty or NaN
   * (each dropped row is reported) instead of refusing the file with a `PARSE` error naming the
   * first one. Default false.
   */
  drop_incomplete_rows?: boolean;
  /**
   * Negate the accelerometer (each negation reported): for data that give the acceleration
   * rather than the specific force, as iOS Core Motion does (−1 g along up at rest), which would
   * calibrate to a mirrored trajectory and a field pointing up (a negative inclination). Sensor
   * Logger's and SensorLog's iOS files are negated already. Default false.
   */
  negate_acc?: boolean;
}

export interface InputFile {
  /** Used for detection and in messages (e.g. `Gyroscope.csv`, `export.zip`). */
  name: string;
  bytes: Uint8Array | ArrayBuffer | string;
}

/**
 * What a CSV file looks like to the generic reader (`inspectCsv`): for choosing its columns by
 * hand when their names say nothing (a `MISSING_COLUMN` error).
 */
export interface CsvLayout {
  file: string;
  /** Field separator detected on the header line: `,` `;` `\t` `|`. */
  separator: string;
  /** `,` inside numbers is the decimal separator (the separator is not `,`). */
  decimal_comma: boolean;
  /** 1-based line of the header (of the first data line when there is none). */
  header_line: number;
  /** No header line: the columns are `column 1`, `column 2`, … (map them by index). */
  headerless: boolean;
  /** Column names in file order. */
  columns: string[];
  /** What the header detection assigned (0-based indices, units read from the names; null where nothing matched): a valid `mapping` as it is. */
  detected: { [K in keyof ColumnMapping]-?: ColumnMapping[K] | null };
  /** Up to 5 first data rows, as text. */
  preview: string[][];
}

export interface Imported {
  recording: Recording;
  format: Format;
  /** What was detected and fixed, as sentences. */
  report: string[];
  /** `android` or `ios` when the file says so. */
  platform: string | null;
  /**
   * What was subtracted from the file's time stamps so that the recording starts at 0 s (the
   * file's time = `recording.t + timeOriginS`); null when nothing was.
   */
  timeOriginS: number | null;
  /**
   * `timeOriginS` is a Unix time (s since 1970, the stamps were epoch times): pass it as
   * `unixTimeOriginS` to `toTrajectoryCsv` / `toGeoJson` to keep the absolute time.
   */
  timeOriginUnix: boolean;
}

/** Absolute time for the trajectory exports. */
export interface TimeOriginOptions {
  /**
   * The Unix time (s) of t = 0 (an import's `timeOriginS` when its `timeOriginUnix`):
   * `toTrajectoryCsv` adds a last column `t_unix_s`, `toGeoJson` the properties
   * `t_start_unix_s`, `t_end_unix_s` and `start_utc`. Null or omitted: relative times only.
   */
  unixTimeOriginS?: number | null;
}

/** The figures of DESIGN §8 (null where not available). */
export interface Metrics {
  /** m/s², simulation only. */
  acc_rmse_mps2: number | null;
  /** deg/s, simulation only. */
  gyr_rmse_dps: number | null;
  /** Gyro-only strapdown vs the reference orientation (deg). */
  orientation_rmse_deg: number | null;
  /** Velocity error after 10 s of free strapdown, RMSE over windows (m/s). */
  velocity_10s_mps: number | null;
  /** Position error after 10 s of free strapdown (m). */
  position_10s_m: number | null;
  /** Velocity error after 10 s integrating the accelerometer with the reference orientation (m/s). */
  integrated_acc_10s_mps: number | null;
  /** Position error after 10 s integrating the accelerometer with the reference orientation (m): the accelerometer's share of `position_10s_m`. */
  integrated_acc_position_10s_m: number | null;
  /**
   * The same after removing the one constant accelerometer bias that minimises it, fitted to
   * the reference (an oracle): the floor of a constant-bias accelerometer model with a perfect
   * gyro (m).
   */
  integrated_acc_position_10s_best_bias_m: number | null;
  /** That oracle bias, sensor frame, subtracted from the accelerometer (m/s²); null without windows. */
  best_constant_acc_bias_mps2: [number, number, number] | null;
  /** Number of 10-s windows scored. */
  windows: number;
  /**
   * With `evaluate(…, {trajectory})`: the navigation's orientation against the reference, as
   * BROAD scores a filter (movement samples, headings not aligned), total / heading /
   * inclination (deg). Absent otherwise.
   */
  fused_total_deg?: number;
  fused_heading_deg?: number;
  fused_inclination_deg?: number;
  /** Present when the reference and the signals span different times (it may be another recording's). */
  reference_note?: string;
}

/** Where the trajectory starts on the map (WGS84). */
export interface GeoOrigin {
  /** Latitude of the trajectory's origin `p = 0` (deg). */
  lat_deg: number;
  /** Longitude of the origin (deg). */
  lon_deg: number;
  /**
   * Rotation of the local frame about the vertical, counter-clockwise seen from above, from
   * true east to the local x axis (deg). 0 when the local frame is true ENU. When the heading
   * is `absolute` (x = magnetic east), **minus** the magnetic declination: a declination D east
   * of north (positive) turns magnetic north clockwise, so `heading_deg = -D`.
   */
  heading_deg: number;
}

export interface ParameterInfo {
  name: ParameterName;
  block: BlockName;
  unit: ParameterUnit;
  meaning: string;
}

/**
 * Error codes of the Rust library, plus the JS-only `NOT_INITIALIZED`, `NO_SENSORS` (no motion
 * sensors, or DeviceMotion data without any rotation rate: no gyroscope), `PERMISSION_DENIED`.
 */
export type ErrorCode =
  | 'TOO_FEW_SAMPLES'
  | 'LENGTH_MISMATCH'
  | 'NON_FINITE'
  | 'NON_MONOTONIC_TIME'
  | 'BAD_SAMPLING'
  | 'IMPLAUSIBLE_UNITS'
  | 'PARSE'
  | 'MISSING_COLUMN'
  | 'UNKNOWN_FORMAT'
  | 'INVALID_OPTIONS'
  | 'INVALID_CALIBRATION'
  | 'SOLVER_FAILURE'
  | 'IO'
  | 'CANCELLED'
  | 'INTERNAL'
  | 'NOT_INITIALIZED'
  | 'NO_SENSORS'
  | 'PERMISSION_DENIED';

/**
 * The errors this library throws. An argument of the wrong kind (a number where a recording is
 * expected, a string for options) is `INVALID_OPTIONS`, as a misspelt or out-of-range option is
 * (`INVALID_CALIBRATION` for a calibration): the message names the function, the argument,
 * what it expects and what it was given ("calibrate: its first argument: expected a Recording
 * …, got the number 5").
 */
export interface ImuSelfcalError extends Error {
  name: 'ImuSelfcalError';
  code: ErrorCode;
  file?: string;
  /** 1-based */
  line?: number;
  /** 1-based */
  column?: number;
  /** 0-based sample index */
  sample?: number;
}

// ---------------------------------------------------------------- functions

/**
 * Instantiate the WebAssembly module (reads/fetches the package's .wasm unless given one): the
 * bytes, a compiled module, a URL (in Node also a file path or `file:` URL), a Request or a
 * Response. Rejects with code `IO` when the file or URL cannot be read (the message and `file`
 * name it), `UNKNOWN_FORMAT` when what was read is not this package's WebAssembly module,
 * `INVALID_OPTIONS` for an argument of no usable kind. Bundled for Node, the package's `.wasm`
 * stays behind: pass its bytes or path (an `IO` error says so). The package is ESM only: in a
 * CommonJS bundle (no `import.meta.url`) `init()` without arguments and `calibrateInWorker`
 * fail with `IO`; `init(bytes)` and the synchronous functions work.
 */
export function init(source?: ArrayBuffer | ArrayBufferView | WasmModule | { readonly href: string } | string | PromiseLike<unknown>): Promise<void>;
export function initSync(source: ArrayBuffer | ArrayBufferView | WasmModule): void;
export function isInitialised(): boolean;
export function isImuSelfcalError(e: unknown): e is ImuSelfcalError;
export function version(): string;
/** Every error code this package can throw (the Rust library's, then the JS-only ones). */
export function errorCodes(): ErrorCode[];
export function defaultOptions(): FullCalibrationOptions;
/** Check (partial) options, as `calibrate` would; returns the full options that would be used. */
export function validateOptions(options?: CalibrationOptions | null): FullCalibrationOptions;
/**
 * Options from the JSON text of an options file, checked as `validateOptions` checks an object;
 * an error gives the line and column in that text.
 */
export function parseOptions(text: string): FullCalibrationOptions;
/**
 * The earth's field at a place and date from the World Magnetic Model (WMM2020/WMM2025, valid
 * 2020-01-01 to 2029-12-31), computed here: nothing is looked up. Pass `magnitude_ut` and
 * `inclination_deg` of the result as `options.earth_field` and `normal_gravity_mps2` as
 * `options.gravity`; `-declination_deg` is the GeoJSON origin's `heading_deg` for an absolute
 * heading. Throws `INVALID_OPTIONS` naming the field.
 */
export function earthFieldAt(place: Place): ModelField;
export function parameterInfo(): ParameterInfo[];
export function scenarios(): Scenario[];
/** Synchronous; in a page prefer `calibrateInWorker`. */
export function calibrate(rec: Recording | RecordingData, options?: CalibrationOptions | null, onProgress?: ProgressCallback): CalibrationResult;
export function apply(calibration: string | Calibration, rec: Recording | RecordingData): Recording;
export function parseCalibration(json: string): Calibration;
export function simulate(scenario: Scenario, options?: SimulateOptions): Simulation;
export function importFiles(files: InputFile[], options?: ImportOptions | null): Imported;
/**
 * The columns of one CSV file and what the header detection made of them, to choose them by
 * hand: complete `detected` and import with `importFiles([file], { format: 'generic_csv',
 * mapping })`. Errors: a zip or binary data (`UNKNOWN_FORMAT`), an empty file (`PARSE`).
 */
export function inspectCsv(file: InputFile): CsvLayout;
/**
 * Score signals against a reference CSV. `truth`: a simulation's truth, to score the
 * accelerometer/gyroscope too (simulation conventions). `trajectory`: a calibration's
 * `trajectory` (or `{q}`, w, x, y, z per sample of the signals), to score the navigation's
 * orientation (`fused_*_deg`).
 */
export function evaluate(
  rec: Recording | RecordingData,
  referenceCsv: string,
  options?: { name?: string; gravity?: number; truth?: SimulationTruth; trajectory?: Trajectory | { q: Float64Array | number[] } },
): Metrics;
export function trivialBaseline(rec: Recording | RecordingData, options?: { gravity?: number }): Recording;
/**
 * Calibrated signals as generic CSV with fixed decimals (1 µm/s², 1e-8 rad/s, 0.1 nT; time
 * stamps exact). A raw recording that must read back exactly: `recording.toCsv()`.
 */
export function toCalibratedCsv(resultOrRecording: CalibrationResult | WorkerCalibrationResult | Recording | RecordingData): string;
export function toTrajectoryCsv(resultOrTrajectory: CalibrationResult | WorkerCalibrationResult | Trajectory, options?: TimeOriginOptions): string;
/** Rows per piece of the chunked CSV exports (default 4096, about 0.5 MB of text). */
export interface PieceOptions {
  rows?: number;
}
/**
 * `toCalibratedCsv`'s text in pieces (the header in the first): joined, exactly its bytes. For a
 * long recording write them one by one (a file stream, a Blob's parts): the whole text is never
 * one string (60 min at 285 Hz: 106 MB, held in wasm memory and again in JS). The rows are not
 * validated again as a recording (a result's were), their lengths are (`LENGTH_MISMATCH`). The
 * first piece is made at the call, so a bad argument throws there.
 */
export function toCalibratedCsvChunks(resultOrRecording: CalibrationResult | WorkerCalibrationResult | Recording | RecordingData, options?: PieceOptions): IterableIterator<string>;
/** `toTrajectoryCsv`'s text in pieces, as `toCalibratedCsvChunks` (136 MB for 60 min at 285 Hz). */
export function toTrajectoryCsvChunks(resultOrTrajectory: CalibrationResult | WorkerCalibrationResult | Trajectory, options?: TimeOriginOptions & PieceOptions): IterableIterator<string>;
export function toGeoJson(resultOrTrajectory: CalibrationResult | WorkerCalibrationResult | Trajectory, origin?: GeoOrigin | null, options?: TimeOriginOptions): string;
export function toCalibrationJson(result: CalibrationResult | WorkerCalibrationResult): string;
export declare const exports: {
  readonly toCalibratedCsv: typeof toCalibratedCsv;
  readonly toTrajectoryCsv: typeof toTrajectoryCsv;
  readonly toGeoJson: typeof toGeoJson;
  readonly toCalibratedCsvChunks: typeof toCalibratedCsvChunks;
  readonly toTrajectoryCsvChunks: typeof toTrajectoryCsvChunks;
  readonly toCalibrationJson: typeof toCalibrationJson;
};

/** Minimal AbortSignal shape (DOM or Node). */
export interface AbortSignalLike {
  readonly aborted: boolean;
  addEventListener(type: 'abort', listener: () => void, options?: { once?: boolean }): void;
  removeEventListener(type: 'abort', listener: () => void): void;
}

export interface WorkerOptions {
  onProgress?: ProgressCallback;
  /** Aborting rejects the promise with code `CANCELLED`. */
  signal?: AbortSignalLike;
  /**
   * The .wasm bytes or module for the worker. Default: the module `init()` compiled in this
   * thread (so a bundled worker needs no .wasm URL); without one the worker loads the package's file.
   */
  wasm?: ArrayBuffer | ArrayBufferView | WasmModule;
}

/**
 * Calibrate in a Web Worker (browsers) or worker thread (Node). `corrected` is plain data there.
 * The worker is `js/worker.js` beside this module; when it does not start (a bundler did not
 * emit it) the promise rejects with code `IO` naming its URL.
 */
export function calibrateInWorker(
  rec: Recording | RecordingData,
  options?: CalibrationOptions | null,
  opts?: WorkerOptions,
): Promise<WorkerCalibrationResult>;

export interface RecordSensorsOptions {
  /** Hz, default 100. */
  frequency?: number;
  /** Default true (Generic Sensor `Magnetometer`, where the browser has it). */
  useMagnetometer?: boolean;
  /** Skip the Generic Sensor API. */
  preferDeviceMotion?: boolean;
  /** Called on every reading with the sample counts. */
  onUpdate?: (counts: { acc: number; gyr: number; mag: number }) => void;
  /** How long to wait for a first reading (ms), default 2000. */
  timeoutMs?: number;
  /** The global object to use (tests). */
  env?: unknown;
}

export interface SensorRecorder {
  readonly source: 'generic-sensor' | 'devicemotion';
  /**
   * Readings with a value so far, per sensor. For DeviceMotion: the events with an
   * acceleration (`acc`) and with a rotation rate (`gyr`); `gyr` staying 0 while `acc` grows
   * means no gyroscope.
   */
  readonly counts: { acc: number; gyr: number; mag: number };
  readonly elapsedMs: number;
  readonly warnings: string[];
  /** Stop and return the capture (for `Recording.fromCapture`). */
  stop(): SensorCapture;
}

/** Record from the Generic Sensor API, else DeviceMotion (asks iOS permission). Call from a user gesture. */
export function recordSensors(options?: RecordSensorsOptions): Promise<SensorRecorder>;

/** @internal */
export function _debugPanic(): never;

/** A compiled `WebAssembly.Module` (typed loosely so that no DOM lib is needed). */
export type WasmModule = object;
