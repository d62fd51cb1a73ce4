// The form-factor view: F_i* on the scene, row sum, reciprocity, heat map, hemicube.
#include "form_factor_view.h"

#include <algorithm>
#include <cmath>

#include <imgui.h>

#if __has_include("formfactors/hemicube.h")
#include "formfactors/hemicube.h"
#define RAD_SANDBOX_HEMICUBE 1
#endif

namespace sandbox {

namespace {

// A perceptually ordered colour map (dark blue -> teal -> yellow), t in [0, 1].
std::array<std::uint8_t, 3> colourMap(double t) {
    static const double stops[5][3] = {{0.05, 0.03, 0.25}, {0.23, 0.32, 0.55}, {0.13, 0.57, 0.55},
                                       {0.37, 0.79, 0.38}, {0.99, 0.91, 0.15}};
    t = std::clamp(t, 0.0, 1.0) * 4.0;
    const int k = std::min(int(t), 3);
    const double f = t - k;
    std::array<std::uint8_t, 3> out{};
    for (int c = 0; c < 3; ++c)
        out[std::size_t(c)] = std::uint8_t(std::lround(255.0 * (stops[k][c] * (1 - f) + stops[k + 1][c] * f)));
    return out;
}

// A distinct colour per element id (golden-ratio hues), for the item buffer.
std::array<std::uint8_t, 3> idColour(int id) {
    const double h = std::fmod(id * 0.618033988749895, 1.0) * 6.0;
    const double s = 0.65, v = 0.55 + 0.4 * ((id * 7) % 5) / 4.0;
    const int k = int(h) % 6;
    const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    double r = v, g = t, b = p;
    switch (k) {
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    case 5: r = v; g = p; b = q; break;
    default: break;
    }
    return {std::uint8_t(r * 255), std::uint8_t(g * 255), std::uint8_t(b * 255)};
}

void put(Image& image, int x, int y, std::array<std::uint8_t, 3> c) {
    std::uint8_t* p = image.rgba.data() + (std::size_t(y) * image.width + x) * 4;
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
    p[3] = 255;
}

}  // namespace

FormFactorView::FormFactorView() {
    DisplaySettings s;
    s.colouring = Colouring::FormFactorRow;
    s.log_scale = true;
    scene_.setSettings(s);
}

bool FormFactorView::hasHemicube() const {
#ifdef RAD_SANDBOX_HEMICUBE
    return true;
#else
    return false;
#endif
}

void FormFactorView::update(Pipeline& pipeline, long picked, const DisplaySettings& display,
                            const std::shared_ptr<const rad::Snapshot>& snapshot) {
    const PipelineStatus status = pipeline.status();
    // The matrix is of the newest mesh (a refinement replaces both): the view shows that mesh,
    // and follows the pick only while the scene view shows it too (an element id of an older
    // mesh names another element in this one). A few milliseconds' wait at most: the worker
    // may be inside a refinement computing the new rows (keep what is shown meanwhile).
    FormFactorLease lease = pipeline.formFactors(std::chrono::milliseconds(5));
    if (lease.busy()) return;
    rad::FormFactorMatrix* matrix = lease.get();
    const std::shared_ptr<const rad::Mesh> shared = matrix ? lease.mesh() : pipeline.mesh();
    const rad::Mesh* mesh = shared.get();
    scene_.setMesh(shared, status.mesh_generation);
    DisplaySettings s = scene_.settings();
    s.smooth = display.smooth;
    s.edges = display.edges;
    s.boundaries = display.boundaries;
    scene_.setSettings(s);
    if (!mesh || !matrix) {
        heat_ready_ = false;
        return;
    }
    const bool older_mesh_shown = snapshot && snapshot->mesh && snapshot->mesh != shared;
    if (older_mesh_shown) picked = -1;
    if (matrix->size() != mesh->size()) return;  // cannot be: the lease pairs them
    if (status.ff_generation != ff_generation_) {
        ff_generation_ = status.ff_generation;
        // With the hemicube kernel, show the item buffer at the kernel's own resolution:
        // the picture is then exactly what produced row i (shown up to N = 512).
        kernel_resolution_ = 0;
        try {
            const auto choice = rad::chooseKernel<rad::FormFactorKernel>(pipeline.spec().form_factors, "sandbox");
            if (choice.entry->name == "hemicube") kernel_resolution_ = int(choice.params.integer("resolution"));
        } catch (const rad::UserError&) {
        }
        if (follow_kernel && kernel_resolution_ > 0) setHemicubeResolution(std::min(kernel_resolution_, 512));
        row_element_ = -2;
        heat_rows_ = 0;
        heat_ready_ = false;
        hemicube_key_ = -2;
    }
    stats_.rows_computed = matrix->rowsComputed();
    stats_.size = matrix->size();
    scene_.setPicked(picked);
    if (picked >= 0 && picked < long(mesh->size()) && picked != row_element_) {
        row_element_ = picked;
        // Row i (computed now if the solver has not needed it yet).
        const auto row = matrix->row(std::size_t(picked));
        row_.assign(row.begin(), row.end());
        stats_.element = picked;
        stats_.row_sum = 0;
        needed_rows_.clear();
        for (std::size_t j = 0; j < row_.size(); ++j) {
            stats_.row_sum += row_[j];
            if (row_[j] > 0) needed_rows_.push_back(j);
        }
        stats_.reciprocity_error = -1;
        stats_.reciprocity_worst = -1;
        stats_.rows_needed = needed_rows_.size();
        stats_.rows_ready = 0;
        rows_requested_ = false;
        scene_.setRow(row_, "F_ij, i = " + std::to_string(picked));
        scene_.setCaption("F_ij from element " + std::to_string(picked));
    }
    if (picked >= 0 && picked == row_element_ && stats_.reciprocity_error < 0) {
        // Reciprocity needs F_ji for every j that i sees: ask the pipeline for the rows
        // that are missing (again if a kernel change or a pause stopped the request).
        const Pipeline::RowsProgress progress = pipeline.rowsProgress();
        const bool ours = progress.key == picked && progress.ff_generation == status.ff_generation;
        if (!ours && (!rows_requested_ || !progress.running)) {
            pipeline.computeRows(needed_rows_, picked);
            rows_requested_ = true;
        } else if (ours) {
            stats_.rows_ready = progress.done;
            if (!progress.running && progress.done == progress.total) computeReciprocity(*mesh, *matrix);
        }
    }
    if (older_mesh_shown)
        scene_.setCaption("F of the newest mesh (" + std::to_string(mesh->size()) +
                          " elements): scrub to it to pick");
    else if (picked < 0)
        scene_.setCaption("pick an element in the scene view");
    if (stats_.rows_computed == stats_.size && heat_rows_ != stats_.rows_computed) {
        buildHeatMap(*matrix);
        heat_rows_ = stats_.rows_computed;
    }
    const rad::Snapshot* snap =
        hemicubeByRadiosity && snapshot && (!snapshot->mesh || snapshot->mesh == shared) ? snapshot.get() : nullptr;
    if (hasHemicube()) {
        if (picked != hemicube_key_) {
            hemicube_key_ = picked;
            items_.clear();
            hemicube_ready_ = false;
            if (picked >= 0 && picked < long(mesh->size())) buildHemicube(*mesh, picked, snap, display);
            hemicube_snapshot_ = snap;
            hemicube_colour_mode_ = hemicubeByRadiosity;
        } else if (!items_.empty() && (snap != hemicube_snapshot_ || hemicube_colour_mode_ != hemicubeByRadiosity)) {
            hemicube_snapshot_ = snap;
            hemicube_colour_mode_ = hemicubeByRadiosity;
            colourHemicube(snap, display);
        }
    }
}

void FormFactorView::computeReciprocity(const rad::Mesh& mesh, rad::FormFactorMatrix& matrix) {
    // Reciprocity A_i F_ij = A_j F_ji over the j that i sees (their rows are all computed).
    const std::size_t i = std::size_t(row_element_);
    const double ai = mesh.elements[i].area;
    double worst = 0;
    long worst_j = -1;
    for (std::size_t j : needed_rows_) {
        const double aij = ai * row_[j];
        if (aij <= 1e-300) continue;
        const double aji = mesh.elements[j].area * matrix.row(j)[i];
        const double e = std::fabs(aij - aji) / aij;
        if (e > worst) {
            worst = e;
            worst_j = long(j);
        }
    }
    stats_.reciprocity_error = worst;
    stats_.reciprocity_worst = worst_j;
    stats_.rows_ready = needed_rows_.size();
}

void FormFactorView::buildHeatMap(rad::FormFactorMatrix& matrix) {
    const std::size_t n = matrix.size();
    const int side = int(std::min<std::size_t>(n, 256));
    std::vector<double> block(std::size_t(side) * side, 0.0);
    double hi = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const auto row = matrix.row(i);
        const std::size_t bi = i * std::size_t(side) / n;
        for (std::size_t j = 0; j < n; ++j) {
            double& cell = block[bi * std::size_t(side) + j * std::size_t(side) / n];
            cell = std::max(cell, row[j]);  // block maximum: small bright features survive
            hi = std::max(hi, row[j]);
        }
    }
    Image image;
    image.width = image.height = side;
    image.rgba.assign(std::size_t(side) * side * 4, 255);
    const double lo = hi * 1e-6;
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x) {
            const double f = block[std::size_t(y) * side + x];
            if (f <= lo || hi <= 0) put(image, x, y, {0, 0, 0});  // zero (or below 1e-6 of the max)
            else put(image, x, y, colourMap(std::log10(f / lo) / 6.0));
        }
    heat_map_.upload(image);
    heat_ready_ = true;
}

void FormFactorView::buildHemicube(const rad::Mesh& mesh, long element, const rad::Snapshot* snapshot,
                                   const DisplaySettings& display) {
#ifdef RAD_SANDBOX_HEMICUBE
    const int n = hemicube_resolution_;
    rad::HemicubeView view;
    try {
        view = rad::renderHemicube(mesh, std::size_t(element), n);
    } catch (const std::exception&) {
        hemicube_ready_ = false;
        return;
    }
    items_.clear();
    for (const rad::HemicubeFace& face : view.faces) items_.push_back({face.width, face.height, face.element});
    colourHemicube(snapshot, display);
#else
    (void)mesh;
    (void)element;
    (void)snapshot;
    (void)display;
#endif
}

void FormFactorView::colourHemicube(const rad::Snapshot* snapshot, const DisplaySettings& display) {
    if (items_.size() != 5) return;
    const int n = items_[0].width;
    // Unfold: top face in the middle, each side face folded out with its horizon outside.
    Image image;
    image.width = image.height = 2 * n;
    image.rgba.assign(std::size_t(4) * n * n * 4, 0);
    for (int y = 0; y < 2 * n; ++y)
        for (int x = 0; x < 2 * n; ++x) put(image, x, y, {38, 40, 46});
    const int half = n / 2;
    auto colour = [&](int id) -> std::array<std::uint8_t, 3> {
        if (id == -1) return {0, 0, 0};         // nothing along this pixel's ray
        if (id < 0) return {110, 0, 110};       // the back of a surface
        if (snapshot && std::size_t(id) < snapshot->radiosity.size()) {
            const auto c = toneMapped(snapshot->radiosity[std::size_t(id)], display);
            return {c[0], c[1], c[2]};
        }
        return idColour(id);
    };
    for (int f = 0; f < 5; ++f) {
        const ItemFace& face = items_[std::size_t(f)];
        for (int row = 0; row < face.height; ++row)
            for (int col = 0; col < face.width; ++col) {
                int X = 0, Y = 0;  // Y upward
                switch (f) {
                case 0: X = half + col; Y = half + row; break;                              // top: a = u, b = v
                case 1: X = 3 * half + (face.height - 1 - row); Y = half + col; break;      // u = +1, a = v
                case 2: X = row; Y = half + (n - 1 - col); break;                           // u = -1, a = -v
                case 3: X = half + (n - 1 - col); Y = 3 * half + (face.height - 1 - row); break;  // v = +1, a = -u
                default: X = half + col; Y = row; break;                                    // v = -1, a = u
                }
                if (X < 0 || Y < 0 || X >= 2 * n || Y >= 2 * n) continue;
                put(image, X, 2 * n - 1 - Y, colour(face.element[std::size_t(row) * face.width + col]));
            }
    }
    hemicube_.upload(image);
    hemicube_ready_ = true;
}

namespace {

// A caption wrapped at `width` pixels from the cursor (so that it never runs past the image
// below it on a narrow screen), in the disabled colour when `dim`.
void caption(const char* text, float width, bool dim = false) {
    ImGui::PushTextWrapPos(ImGui::GetCursorPosX() + width);
    if (dim) ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
    ImGui::TextWrapped("%s", text);
    if (dim) ImGui::PopStyleColor();
    ImGui::PopTextWrapPos();
}

}  // namespace

void FormFactorView::draw(ImVec2 size, Pipeline& pipeline) {
    const ImGuiStyle& style = ImGui::GetStyle();
    const float text_h = ImGui::GetTextLineHeightWithSpacing();
    const float top_y = ImGui::GetCursorPosY();
    char text[256];
    if (stats_.element >= 0) {
        if (stats_.reciprocity_error >= 0)
            std::snprintf(text, sizeof text, "i = %ld   row sum %.6f   reciprocity max_j |AiFij - AjFji| / AiFij = %.3g (j = %ld)",
                          stats_.element, stats_.row_sum, stats_.reciprocity_error, stats_.reciprocity_worst);
        else
            std::snprintf(text, sizeof text, "i = %ld   row sum %.6f   reciprocity: computing the rows j that i sees",
                          stats_.element, stats_.row_sum);
        caption(text, size.x);
        if (stats_.reciprocity_error < 0 && stats_.rows_needed > 0) {
            char overlay[64];
            std::snprintf(overlay, sizeof overlay, "rows %zu of %zu", stats_.rows_ready, stats_.rows_needed);
            ImGui::ProgressBar(float(stats_.rows_ready) / float(stats_.rows_needed), ImVec2(size.x, 0), overlay);
        }
    } else {
        caption("click an element in the scene view", size.x, true);
    }
    const float avail_h = std::max(size.y - (ImGui::GetCursorPosY() - top_y), 40.0f);
    const float left_w = std::floor(size.x * 0.5f);
    scene_.show(ImVec2(left_w, avail_h));
    ImGui::SameLine();
    ImGui::BeginGroup();
    const float right_w = size.x - left_w - style.ItemSpacing.x;
    const int columns = hasHemicube() ? 2 : 1;
    // Room under the images: two caption lines above, one widget line below.
    const float image_side = std::max(
        16.0f, std::min((right_w - (columns - 1) * style.ItemSpacing.x) / columns - 2.0f,
                        avail_h - 2 * text_h - ImGui::GetFrameHeightWithSpacing() - style.ItemSpacing.y));
    // Heat map; the hemicube's column starts at a fixed place, however wide the first is.
    const float column_x = image_side + style.ItemSpacing.x;  // SameLine(x): from the group's left
    ImGui::BeginGroup();
    caption("F (log scale, N x N)", image_side);
    if (heat_ready_) {
        ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(heat_map_.id())),
                     ImVec2(image_side, image_side));
        const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
        heat_rect_ = {lo.x, lo.y, hi.x, hi.y};
        if (ImGui::IsItemHovered() && stats_.size > 0) {
            const double u = (ImGui::GetIO().MousePos.x - lo.x) / (hi.x - lo.x);
            const double v = (ImGui::GetIO().MousePos.y - lo.y) / (hi.y - lo.y);
            ImGui::SetTooltip("rows ~%zu, columns ~%zu", std::size_t(v * stats_.size), std::size_t(u * stats_.size));
        }
    } else {
        heat_rect_ = {0, 0, 0, 0};
        std::snprintf(text, sizeof text, "%zu of %zu rows", stats_.rows_computed, stats_.size);
        caption(text, image_side, true);
        const PipelineStatus status = pipeline.status();
        if (status.running && status.stage == "form factors") {
            ImGui::ProgressBar(float(status.stage_fraction), ImVec2(image_side, 0));
        } else if (pipeline.formFactors(std::chrono::milliseconds(0))) {
            ImGui::BeginDisabled(status.running);
            if (ImGui::Button("all rows")) pipeline.computeAllFormFactors();
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("Compute every row of F (for the heat map)");
            ImGui::EndDisabled();
            if (status.running) caption("(after the solve)", image_side, true);
        }
    }
    ImGui::EndGroup();
    if (hasHemicube()) {
        ImGui::SameLine(column_x);
        ImGui::BeginGroup();
        std::snprintf(text, sizeof text, "hemicube of i (N = %d)", hemicube_resolution_);
        caption(text, image_side);
        if (hemicube_ready_ && stats_.element >= 0) {
            ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(hemicube_.id())),
                         ImVec2(image_side, image_side));
            const ImVec2 lo = ImGui::GetItemRectMin(), hi = ImGui::GetItemRectMax();
            hemicube_rect_ = {lo.x, lo.y, hi.x, hi.y};
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("the item buffer: five faces unfolded, top in the middle; colour = element id%s",
                                  hemicubeByRadiosity ? " (now: B)" : "");
        } else {
            hemicube_rect_ = {0, 0, 0, 0};
            caption("pick an element", image_side, true);
        }
        ImGui::Checkbox("by B", &hemicubeByRadiosity);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("colour the item buffer by radiosity instead of by element id");
        ImGui::EndGroup();
    }
    ImGui::EndGroup();
}

}  // namespace sandbox
