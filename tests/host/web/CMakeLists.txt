# host/web: the live page's server over real loopback sockets (label web).
ahrs_add_gtest(host_web_server_test SOURCES test_live_server.cpp LIBS ahrs_web LABELS web
               TIMEOUT 120)
