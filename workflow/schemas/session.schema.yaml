$schema: "https://json-schema.org/draft/2020-12/schema"
title: session.yaml
description: >
  One session folder under raw/ (see docs/session_format.md). Field tests name two or more
  observers; calibration sessions name one log.
type: object
required: [kind]
properties:
  kind:
    enum: [field_test, magnetometer_sweep, gyro_stationary, gps_static]
  description: {type: string}
  date:
    description: recording date (YYYY-MM-DD); used for the magnetic declination
    type: string
    pattern: "^[0-9]{4}-[0-9]{2}-[0-9]{2}$"
  declination_deg:
    description: magnetic declination, degrees east of true north
    type: number
    minimum: -180
    maximum: 180
  target:
    $ref: "#/$defs/geodetic"
  truth:
    $ref: "#/$defs/geodetic"
  log:
    $ref: "#/$defs/relpath"
  format:
    $ref: "#/$defs/format"
  clock_offset_s: {type: number}
  observers:
    type: object
    minProperties: 2
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties: {$ref: "#/$defs/observer"}
  pairing:
    enum: [elapsed, clock]
  pairing_tolerance_s:
    type: number
    exclusiveMinimum: 0
  window_s:
    type: array
    items: {type: number, minimum: 0}
    minItems: 2
    maxItems: 2
  calibration:
    type: object
    additionalProperties: false
    properties:
      magnetometer: {$ref: "#/$defs/session_id"}
      gyroscope: {$ref: "#/$defs/session_id"}
      gps: {$ref: "#/$defs/session_id"}
  params:
    description: per-session overrides of config.yaml sections (same names)
    type: object
  simulated:
    description: set by the simulator; true for synthetic recordings
    type: boolean
  paper_ref:
    description: key of this test in shared/reference/paper_values.yaml (bundled sessions)
    type: string
additionalProperties: false
allOf:
  - if: {properties: {kind: {const: field_test}}}
    then:
      required: [observers]
      not: {required: [log]}
  - if: {properties: {kind: {enum: [magnetometer_sweep, gyro_stationary, gps_static]}}}
    then:
      required: [log]
      not: {required: [observers]}
  - if: {properties: {kind: {const: gps_static}}}
    then: {required: [truth]}
$defs:
  session_id:
    type: string
    pattern: "^[A-Za-z0-9_-]+$"
  relpath:
    type: string
    minLength: 1
    not: {pattern: "^/|\\.\\."}
  format:
    enum: [sensorfusion, gnsslogger, csv]
  geodetic:
    type: object
    required: [lat, lon]
    additionalProperties: false
    properties:
      lat: {type: number, minimum: -90, maximum: 90}
      lon: {type: number, minimum: -180, maximum: 180}
      alt_m: {type: number}
  observer:
    type: object
    required: [log]
    additionalProperties: false
    properties:
      log: {$ref: "#/$defs/relpath"}
      format: {$ref: "#/$defs/format"}
      pointing_axis:
        description: device-frame unit direction that points at the target
        type: array
        items: {type: number}
        minItems: 3
        maxItems: 3
      surveyed:
        type: object
        additionalProperties: false
        required: [distance_m, bearing_deg]
        properties:
          distance_m: {type: number, exclusiveMinimum: 0}
          bearing_deg: {type: number, minimum: -360, maximum: 360}
          height_m: {type: number}
      clock_offset_s: {type: number}
