"""Documents in and out: safe YAML/JSON reading with size limits, atomic writes, the CL-CBS
instance and schedule formats, CSV exports, and the one loader that dispatches on a document's
format. Below the model: nothing here imports it (plans are read through their public fields).
"""
