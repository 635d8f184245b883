export { recordSensors, RecordSensorsOptions, SensorRecorder, SensorCapture } from './index.js';
