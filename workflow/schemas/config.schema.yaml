$schema: "https://json-schema.org/draft/2020-12/schema"
title: config/config.yaml
description: Every tunable of the Sightline pipeline. Each section is owned by one stage family.
type: object
required: [paths, zero_error]
additionalProperties: false
properties:
  paths:
    type: object
    additionalProperties: false
    required: [raw_dir, intermediate_dir, reports_dir, paper_values]
    properties:
      raw_dir: {type: string, minLength: 1}
      intermediate_dir: {type: string, minLength: 1}
      reports_dir: {type: string, minLength: 1}
      paper_values: {type: string, minLength: 1}
  zero_error:
    type: object
    additionalProperties: false
    required: [scenarios_file, max_error_2d_m]
    properties:
      scenarios_file: {type: string}
      max_error_2d_m: {type: number, exclusiveMinimum: 0}
