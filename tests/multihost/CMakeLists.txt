# Multi-host tests (docs/multihost.md): "hosts" are network namespaces joined through a
# bridge namespace (scripts/lib/netns.sh), created and removed by each test; real mvpd processes,
# real Cyclone DDS over veth links. Shell scripts (they drive ip, tc and several daemons), run by
# ctest inside scripts/test.sh's private namespace. Label `multihost`; exit 77 = skipped (no root,
# or no netem in this kernel). Serial: the daemons run the demo model on the CPU.
if(TARGET mvpd)
  set(mvpd_multihost_tests
      netns        # the harness: discovery across the links, isolation, teardown on SIGTERM
      configs      # config/examples/multihost/ validates and matches the demo's calibrations
      demo         # scripts/multihost-demo.sh --frames 20
      restart      # a capture node killed and restarted
      losecamera   # one camera of five lost: the stream keeps its people
      netem        # delay and loss on a link (skipped without sch_netem)
      slowlink     # a rate-limited link: drops counted, capture nodes never stall
      tworigs      # two rigs on one network do not mix
      equal:raw    # the split rig's poses equal the single-host daemon's (raw frames: bit-exact)
      equal:jpeg)  # ... within a tolerance with JPEG frames
  foreach(entry ${mvpd_multihost_tests})
    string(REPLACE ":" ";" parts "${entry}")
    list(GET parts 0 script)
    list(LENGTH parts n)
    set(name ${script})
    set(args)
    if(n GREATER 1)
      list(GET parts 1 args)
      set(name ${script}_${args})
    endif()
    add_test(NAME multihost.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}_test.sh ${args})
    mvpd_timeout(limit 300)
    set_tests_properties(multihost.${name} PROPERTIES
      LABELS multihost
      RUN_SERIAL TRUE
      TIMEOUT ${limit}
      SKIP_RETURN_CODE 77
      ENVIRONMENT "MH_BUILD_DIR=${PROJECT_BINARY_DIR};MH_PYTHON=/usr/bin/python3")
  endforeach()
endif()
