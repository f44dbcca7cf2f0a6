defaults:
  - rerun_schema
  - _self_

mode: "off"
