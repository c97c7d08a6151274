# px_stream: frames over the network (docs/streaming.md). ZeroMQ's headers stay in
# publisher.cpp, subscriber.cpp and curve_keys.cpp, Draco's in io/, zstd's in frame_codec.cpp.
add_library(px_stream frame_message.cpp frame_codec.cpp frame_assembler.cpp chunk_cull.cpp curve_keys.cpp publisher.cpp subscriber.cpp
  stream_source.cpp serve.cpp)
target_link_libraries(px_stream PUBLIC px_source px_lod px_display px_core PRIVATE px_io cppzmq ZLIB::ZLIB PkgConfig::ZSTD
  TBB::tbb Threads::Threads parallax_warnings)
