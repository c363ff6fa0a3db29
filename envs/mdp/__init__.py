"""Observation, reward, termination and event terms: plain functions of the env."""
