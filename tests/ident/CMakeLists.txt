# lqdg-ident (tools/python/lqdg_ident; docs/identification.md), label ident: the command end
# to end on SIL flights with its refusals (ident_cli, ~50 s), the recovery of perturbed rigs'
# parameters and the redesign (ident_sil_recovery: tools/scripts/ident-validate.sh --quick,
# ~15 s; the full table is the documented command without --quick), and an LCM log of a
# --realtime flight read through lqdg_log (ident_lcm, ~20 s, network namespace), and the rig's
# path: lqdg-cmd hold --excite flying lqdg-fw --sim-rig, identified from its log (ident_fw). They skip
# (77) without a Python that has the packages of tools/python/requirements.txt
# ($LQDG_PYTHON, else <repo>/.venv: tools/scripts/venv.sh), and fail if $LQDG_PYTHON names
# one without them (tests/support/python.sh). ident_weights (~3 s, no SIL): the
# --weights rule on a hand-made config and the claim behind it by an independent design.
add_test(NAME ident_weights COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_ident_weights.sh)
set_tests_properties(ident_weights PROPERTIES LABELS "ident" SKIP_RETURN_CODE 77 TIMEOUT 120)
if(TARGET lqdg-sil)
  lqdg_program(ident_sil lqdg-sil)  # the emulator's wrapper in the aarch64 preset
endif()
if(ident_sil)
  add_test(NAME ident_cli
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_ident_cli.sh ${ident_sil}
                   ${CMAKE_CURRENT_BINARY_DIR}/ident_cli)
  set_tests_properties(ident_cli PROPERTIES LABELS "ident;sil" SKIP_RETURN_CODE 77 TIMEOUT 300)
  add_test(NAME ident_sil_recovery
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_ident_recovery.sh ${ident_sil}
                   ${CMAKE_CURRENT_BINARY_DIR}/ident_sil_recovery)
  set_tests_properties(ident_sil_recovery PROPERTIES LABELS "ident;sil" SKIP_RETURN_CODE 77
                       TIMEOUT 300)
  if(TARGET lqdg-lcm-logcheck AND TARGET lqdg_lcm_python)
    get_target_property(ident_lcm_py_dir lqdg_lcm_python LQDG_PYTHON_DIR)
    add_test(NAME ident_lcm
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_ident_lcm.sh
                     $<TARGET_FILE:lqdg-lcm-logcheck> $<TARGET_FILE:lqdg-sil>
                     ${ident_lcm_py_dir} ${CMAKE_CURRENT_BINARY_DIR}/ident_lcm)
    set_tests_properties(ident_lcm PROPERTIES LABELS "ident;lcm;sil;netns" SKIP_RETURN_CODE 77
                         TIMEOUT 300 RUN_SERIAL TRUE)
    if(LQDG_LONG_TESTS AND TARGET lqdg-fw AND TARGET lqdg-cmd)
      # The rig path: lqdg-cmd hold --excite -> lqdg-fw --sim-rig -> a log -> lqdg-ident (~25 s).
      # Real time without RT priority: a loaded machine's late steps make it fail safe or fit
      # worse, so it is not in CI (label long): cmake --preset ci -DLQDG_LONG_TESTS=ON.
      add_test(NAME ident_fw
               COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_ident_fw.sh $<TARGET_FILE:lqdg-fw>
                       $<TARGET_FILE:lqdg-cmd> $<TARGET_FILE:lqdg-lcm-logcheck>
                       ${ident_lcm_py_dir} ${CMAKE_CURRENT_BINARY_DIR}/ident_fw)
      set_tests_properties(ident_fw PROPERTIES LABELS "long;ident;lcm;netns" SKIP_RETURN_CODE 77
                           TIMEOUT 300 RUN_SERIAL TRUE)
    endif()
  endif()
endif()
