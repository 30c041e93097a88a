# For the workflow tests that rerun the quick study only to check something else (a planted data set, a
# resume after SIGKILL): the EDEM-reproduction stage off, which the main quick-study test covers.
edem_reproduction:
  enabled: false
