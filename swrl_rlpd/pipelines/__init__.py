"""Pipelines over every area: the Table I comparison (`swrl-rlpd compare`: train every method,
evaluate them on the same cases, report) and `make demo`. They may import any area; no area
imports them."""
