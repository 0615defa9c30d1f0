"""The calibration study on a machine: sensitivity, identifiability, covariance, identification,
model comparison, the paper's data and its reproduction, readings files.
"""
