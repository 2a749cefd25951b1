# The Python package python/runout (README.md, "From Python"), with Debian's /usr/bin/python3 (python3-zmq,
# python3-h5py, python3-numpy; python3-matplotlib for the example). test_python_package: the client against
# a real runoutd (tests/python/test_client.py; `runout watch` of a settling job too). test_python_install: `pip install ./python` into a fresh
# venv, offline. test_sweep_notebook: examples/sweep_notebook.py runs to a saved figure.
add_test(NAME test_python_package
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/test_client.py $<TARGET_FILE:runoutd>)
set_tests_properties(test_python_package PROPERTIES TIMEOUT 600
                     ENVIRONMENT "RUNOUT_CLI=$<TARGET_FILE:runout>")
add_test(NAME test_python_install
         COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/test_install.sh $<TARGET_FILE:runoutd> ${CMAKE_SOURCE_DIR})
set_tests_properties(test_python_install PROPERTIES TIMEOUT 300)
add_test(NAME test_sweep_notebook
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/run_notebook.py $<TARGET_FILE:runoutd>)
set_tests_properties(test_sweep_notebook PROPERTIES TIMEOUT 600)
# test_campaign: bench/campaign.py (a resumable campaign: submit, collect, top-up, nothing run twice) and
# bench/validation_report.py (docs/validation.md from the table) on a tiny sphere campaign, real runoutd.
add_test(NAME test_campaign
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/test_campaign.py $<TARGET_FILE:runoutd>
                 ${CMAKE_BINARY_DIR})
set_tests_properties(test_campaign PROPERTIES TIMEOUT 600)
