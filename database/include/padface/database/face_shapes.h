#pragma once
// The training shapes of the learned stranger neutral (tracking/
// stranger_model.h): every image of the labelled face collections through
// dlib as a still, its 68 landmarks in the head frame, with its person and
// whether it is that person's neutral.
//   JAFFE (jaffe_dir, as ReadJaffeEntries): set "jaffe", subject KA..YM, NE
//     neutral, the other six categories expressive;
//   faces_dir (../shared/data/faces): set "london" (london/neutral/NNN_03.jpg
//     neutral, london/smiling/NNN_08.jpg expressive HAP, person NNN) and set
//     "canada" (canada/neutral/*.jpg neutral, person = file stem).
// Images without a face are listed in *left_out ("path: reason") and not
// returned. Either folder may be empty (not used); fails when a folder given
// is not what it should be or an image cannot be read.
// THREAD SAFETY: reentrant (its own tracker).

#include <functional>
#include <string>
#include <vector>

#include "padface/core/status.h"
#include "padface/tracking/stranger_model.h"

namespace padface::database {

Expected<std::vector<tracking::ShapeSample>> CollectFaceShapes(
    const std::string& jaffe_dir, const std::string& faces_dir, std::vector<std::string>* left_out,
    const std::function<void(size_t, size_t)>& progress = {});

// `samples` without the people named in `exclude` ("SET:SUBJECT" each);
// *left_out counts the shapes taken out. Fails naming an entry that is not
// SET:SUBJECT, or (when `exclude` is not empty) when it matches no shape of
// `origin`.
Expected<std::vector<tracking::ShapeSample>> ExcludeSubjects(
    const std::vector<tracking::ShapeSample>& samples, const std::vector<std::string>& exclude,
    const std::string& origin, size_t* left_out);

}  // namespace padface::database
