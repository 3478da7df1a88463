add_executable(unit_transport transport_test.cc)
target_link_libraries(unit_transport PRIVATE glocal_transport GTest::gtest_main)
glocal_target_options(unit_transport)
# Cases without DDS entities run as discovered; each case that creates DDS entities gets its own
# domain (105..110), so ctest -j never lets two of them discover each other's endpoints.
gtest_discover_tests(unit_transport TEST_FILTER "ReaderQueue.*:Convert.*"
                     PROPERTIES ENVIRONMENT GLOCAL_DDS_DOMAIN=101 TIMEOUT 120)
glocal_gtest_case(unit_transport unit.transport.participant Participant.* 105 120)
glocal_gtest_case(unit_transport unit.transport.pubsub_take_before PubSub.TakeBeforeDeliversOnlyEarlierStampsInOrder 106 120)
glocal_gtest_case(unit_transport unit.transport.pubsub_invalid PubSub.InvalidMessagesAreDroppedAndCounted 107 120)
glocal_gtest_case(unit_transport unit.transport.pubsub_loan PubSub.LoanedBlockBatchArrivesAndUnwrittenLoanIsReturned 108 120)
glocal_gtest_case(unit_transport unit.transport.lockstep_ticks Lockstep.MembersSeeEveryTickInOrderThenStop 109 120)
glocal_gtest_case(unit_transport unit.transport.lockstep_start_timeout Lockstep.StartTimeoutNamesTheMissingMember 110 120)
