# The layers link only downward (docs/architecture.md). These two programs are
# the same source, which calls the engine: linked as a features-layer program
# it must fail with an undefined reference, since the features layer does not
# link the engine (nor anything above it); linked as a program of the run
# layer, which sits above the engine, it must link. The tests build them on
# demand, one at a time (both run the build tool in this build tree).
add_executable(layering_upward_call EXCLUDE_FROM_ALL calls_engine.cc)
target_link_libraries(layering_upward_call PRIVATE horde_features)
add_executable(layering_downward_call EXCLUDE_FROM_ALL calls_engine.cc)
target_link_libraries(layering_downward_call PRIVATE horde_run)

add_test(NAME layering.upward_call_fails_to_link
         COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target layering_upward_call)
set_tests_properties(layering.upward_call_fails_to_link PROPERTIES
    PASS_REGULAR_EXPRESSION "undefined reference to `horde::Horde::create"
    RESOURCE_LOCK build_tree)
add_test(NAME layering.downward_call_links
         COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target layering_downward_call)
set_tests_properties(layering.downward_call_links PROPERTIES RESOURCE_LOCK build_tree)
