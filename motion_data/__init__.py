"""The motion manifest as package data (``ceer_motion_data``), for installed (non-editable) use."""
