"""Hydra configs of ceer, packaged as ``ceer_conf`` so installed scripts find them."""
