"""Verification of the generated code against the Python reference step: the back-to-back
checks that compile and run the C (:mod:`.back_to_back`), the Structured Text interpreter
(:mod:`.st_eval`) and the reference's numpy twin for many memoryless states at once
(:mod:`.batch`, where a compiled step can take its place)."""
