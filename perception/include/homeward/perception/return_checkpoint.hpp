#pragma once
// Where the return had got to, kept beside the map (MAPDIR/return-checkpoint) so that a
// perception process restarted in the middle of a return searches the route from there first
// rather than from one end: on a 450 m route the whole search takes about ten seconds, the
// neighbourhood of the checkpoint a fraction of one.
//
// The file is one line, "trunk <vertex id>", replaced atomically (written beside and renamed),
// so a crash leaves the old one or the new one. A process crash loses nothing that rename has
// done (the page cache outlives the process); after a power loss the map itself is what
// matters, and a stale or missing checkpoint only costs the longer search. A checkpoint older
// than the map's newest segment belongs to an earlier mission and is ignored.

#include <cstdint>
#include <optional>
#include <string>

namespace homeward::perception {

/// Writes the checkpoint; false (and nothing changed) if it cannot be written.
bool write_return_checkpoint(const std::string& map_dir, uint64_t trunk);
/// The checkpoint's trunk, if there is a readable one at least as new as the map.
std::optional<uint64_t> read_return_checkpoint(const std::string& map_dir);

}  // namespace homeward::perception
