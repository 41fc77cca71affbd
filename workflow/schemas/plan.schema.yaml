$schema: "https://json-schema.org/draft/2020-12/schema"
title: plan.yaml
description: >
  A plan of a field test (raw/<name>/plan.yaml, docs/planning.md): the approximate target, the
  observers whose place is fixed, how many free observers to place and where they may stand,
  and the expected conditions. Positions are WGS-84 degrees (lat, lon), heights metres.
type: object
required: [target, free_observers]
additionalProperties: false
properties:
  description: {type: string}
  target:
    description: exactly one of point, circle (an area) or polygon (an area, GeoJSON)
    type: object
    additionalProperties: false
    minProperties: 1
    maxProperties: 1
    properties:
      point: {$ref: "#/$defs/geodetic"}
      circle:
        type: object
        required: [lat, lon, radius_m]
        additionalProperties: false
        properties:
          lat: {$ref: "#/$defs/lat"}
          lon: {$ref: "#/$defs/lon"}
          alt_m: {type: number}
          radius_m: {type: number, exclusiveMinimum: 0, maximum: 5000}
      polygon: {$ref: "#/$defs/polygon"}
  fixed_observers:
    description: observers whose place is fixed, by id
    type: object
    propertyNames: {$ref: "#/$defs/observer_id"}
    additionalProperties: {$ref: "#/$defs/geodetic"}
  free_observers:
    type: object
    required: [count, region]
    additionalProperties: false
    properties:
      count: {type: integer, minimum: 1, maximum: 2}
      names:
        description: ids of the free observers (default B, C, ... after the fixed ones)
        type: array
        items: {$ref: "#/$defs/observer_id"}
        uniqueItems: true
      region:
        description: where they may stand; exactly one of ring, box or polygon
        type: object
        additionalProperties: false
        minProperties: 1
        maxProperties: 1
        properties:
          ring:
            description: ranges (m) around the target's centre
            type: object
            required: [min_range_m, max_range_m]
            additionalProperties: false
            properties:
              min_range_m: {type: number, exclusiveMinimum: 0}
              max_range_m: {type: number, exclusiveMinimum: 0, maximum: 10000}
          box:
            type: object
            required: [south, west, north, east]
            additionalProperties: false
            properties:
              south: {$ref: "#/$defs/lat"}
              north: {$ref: "#/$defs/lat"}
              west: {$ref: "#/$defs/lon"}
              east: {$ref: "#/$defs/lon"}
          polygon: {$ref: "#/$defs/polygon"}
      resolution_m:
        description: grid spacing of the search (default planning.resolution_m)
        type: number
        exclusiveMinimum: 0
  conditions:
    type: object
    additionalProperties: false
    properties:
      magnetometer_calibrated: {type: boolean}
      duration_s:
        description: length of the recording that will be averaged, s
        type: number
        exclusiveMinimum: 0
        maximum: 86400
      holding: {enum: [hand_held, tripod]}
      method: {enum: [2d, ls3d, ls3d_weighted]}
      positions: {enum: [gps, surveyed]}
$defs:
  observer_id:
    type: string
    pattern: "^[A-Za-z0-9_-]+$"
  lat: {type: number, minimum: -90, maximum: 90}
  lon: {type: number, minimum: -180, maximum: 180}
  geodetic:
    type: object
    required: [lat, lon]
    additionalProperties: false
    properties:
      lat: {$ref: "#/$defs/lat"}
      lon: {$ref: "#/$defs/lon"}
      alt_m: {type: number}
  polygon:
    description: a GeoJSON Polygon (RFC 7946), [lon, lat] positions, first ring the exterior
    type: object
    required: [type, coordinates]
    additionalProperties: false
    properties:
      type: {const: Polygon}
      coordinates:
        type: array
        minItems: 1
        items:
          type: array
          minItems: 4
          items:
            type: array
            minItems: 2
            maxItems: 3
            prefixItems: [{$ref: "#/$defs/lon"}, {$ref: "#/$defs/lat"}]
            items: {type: number}
