description: >
  The GVS model service alone: wrist_model/compute_dynamics, /wrist_model/compute_statics and the RViz
  markers. Useful to query the model from a notebook or another machine.
nodes:
  - name: wrist_model
    package: wrist_model
    executable: model_node
    params_files: [wrist_model/config/wrist_model.yaml]
