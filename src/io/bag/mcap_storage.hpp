#pragma once
/// @file
/// The MCAP reader's entry point for bytes from anywhere (a file, a buffer): OpenMcapStorage
/// of message_source.hpp opens the file and calls it.

#include <memory>

#include "byte_input.hpp"
#include "message_source.hpp"

namespace navmap::io::bag {

/// Reads an MCAP file from `input`. Throws ParseError (errors.path()) when it does not start
/// with the MCAP magic.
std::unique_ptr<MessageSource> OpenMcapStorage(std::unique_ptr<ByteInput> input,
                                               BagErrors& errors);

}  // namespace navmap::io::bag
