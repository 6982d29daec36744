# Errors, text conversions, the progress bar and the memory probe: used by every library, and
# depending on nothing but the standard library.
quadrics_add_library(quadrics_util quadrics::util)
