# px_stream: frames over the network (docs/streaming.md). ZeroMQ's headers stay in
# publisher.cpp, subscriber.cpp and curve_keys.cpp, Draco's in io/.
add_library(px_stream frame_message.cpp frame_codec.cpp curve_keys.cpp publisher.cpp subscriber.cpp stream_source.cpp serve.cpp)
target_link_libraries(px_stream PUBLIC px_source px_lod px_display px_core PRIVATE px_io cppzmq ZLIB::ZLIB Threads::Threads
  parallax_warnings)
