// The OpenAPI 3 document of dot3d, served at /openapi.json. tests/server/api_test.cpp checks that
// it lists exactly the routes the server answers.

#include "service.hpp"

#include "dot3/parameters.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

namespace dot3::server {

namespace {

nlohmann::json error_ref(const char *description) {
    return {{"description", description},
            {"content",
             {{"application/json", {{"schema", {{"$ref", "#/components/schemas/Error"}}}}}}}};
}

nlohmann::json model_body() {
    return {
        {"required", true},
        {"content",
         {{"application/json", {{"schema", {{"$ref", "#/components/schemas/SceneDocument"}}}}},
          {"model/gltf-binary", {{"schema", {{"type", "string"}, {"format", "binary"}}}}},
          {"model/gltf+json", {{"schema", {{"type", "object"}}}}},
          {"multipart/form-data",
           {{"schema",
             {{"type", "object"},
              {"properties",
               {{"scene",
                 {{"type", "string"}, {"description", "the scene document without mesh or gltf"}}},
                {"model", {{"type", "string"}, {"format", "binary"}}},
                {"environment",
                 {{"type", "string"},
                  {"format", "binary"},
                  {"description", "shading=pbr: an equirectangular Radiance .hdr or OpenEXR "
                                  ".exr that replaces the built-in environment"}}},
                {"file",
                 {{"type", "string"},
                  {"format", "binary"},
                  {"description",
                   "one part per file the glTF names, matched by filename"}}}}}}}}}}}};
}

/// The body of a work route: a model, or none with asset=ID (a stored asset).
nlohmann::json work_body() {
    nlohmann::json body = model_body();
    body["required"] = false;
    body["description"] = "the model; none (or empty) with asset=ID";
    return body;
}

/// The asset=ID query parameter of the work routes.
nlohmann::json asset_parameter() {
    return {{"name", "asset"},
            {"in", "query"},
            {"required", false},
            {"description",
             "a stored asset's id (POST /v1/assets): render it without sending the model; 404 "
             "asset_unknown when this replica does not hold it (upload again and retry)"},
            {"schema", {{"type", "string"}, {"pattern", "^[0-9a-f]{64}$"}}}};
}

/// A number as JSON: an integer where it is whole (1, not 1.0).
nlohmann::json json_number(double v) {
    return v == std::floor(v) && std::fabs(v) < 1e15 ? nlohmann::json(static_cast<long long>(v))
                                                     : nlohmann::json(v);
}

/// A parameter's schema as dot3/parameters.hpp types it: in the query (text) or in the scene
/// document (JSON), where colours are linear numbers and names may be indices.
nlohmann::json schema(const Parameter &p, bool in_document) {
    using T = ParameterType;
    nlohmann::json s;
    const auto range = [&](nlohmann::json &into) {
        if (std::isfinite(p.min))
            into["minimum"] = json_number(p.min);
        if (std::isfinite(p.max))
            into["maximum"] = json_number(p.max);
    };
    switch (p.type) {
    case T::integer:
        s = {{"type", "integer"}};
        range(s);
        for (std::string_view v : p.values) {
            s["enum"].push_back(std::stoi(std::string(v)));
        }
        break;
    case T::number:
        s = {{"type", "number"}};
        range(s);
        break;
    case T::numbers:
    case T::direction:
    case T::colour:
        if (p.type == T::colour && !in_document) {
            s = {{"type", "string"},
                 {"pattern",
                  p.count == 4 ? "^#?([0-9A-Fa-f]{6}|[0-9A-Fa-f]{8})$" : "^#?[0-9A-Fa-f]{6}$"}};
            break;
        }
        s = {{"type", "array"}, {"items", {{"type", "number"}}}};
        range(s["items"]);
        s["minItems"] = s["maxItems"] = p.type == T::direction ? 3 : p.count;
        break;
    case T::choice:
        s = {{"type", "string"}};
        for (std::string_view v : p.values) {
            s["enum"].push_back(std::string(v));
        }
        break;
    case T::choices: {
        nlohmann::json item = {{"type", "string"}};
        std::string alternatives;
        for (std::string_view v : p.values) {
            item["enum"].push_back(std::string(v));
            alternatives += (alternatives.empty() ? "" : "|") + std::string(v);
        }
        s = in_document
                ? nlohmann::json{{"type", "array"},
                                 {"items", item},
                                 {"minItems", 1},
                                 {"maxItems", p.count}}
                : nlohmann::json{{"type", "string"},
                                 {"pattern", "^(" + alternatives + ")(,(" + alternatives + "))*$"}};
        break;
    }
    case T::name:
        s = in_document ? nlohmann::json{{"oneOf",
                                          {{{"type", "string"}, {"minLength", 1}},
                                           {{"type", "integer"}, {"minimum", 0}}}}}
                        : nlohmann::json{{"type", "string"}, {"minLength", 1}};
        break;
    case T::boolean: s = {{"type", "boolean"}}; break;
    }
    if (!p.word.empty() && !in_document) {
        // camera=asset or asset:N besides the numbers.
        s = {{"oneOf",
              {s, {{"type", "string"}, {"pattern", "^" + std::string(p.word) + "(:[0-9]+)?$"}}}}};
    }
    s["description"] = describe(p);
    return s;
}

/// The query parameters of /v1/render and /v1/jobs: every parameter with a query name. Lists
/// are comma-separated (style form, not exploded).
nlohmann::json render_parameters() {
    nlohmann::json params = nlohmann::json::array();
    for (const Parameter &p : parameters()) {
        if (p.name.empty()) {
            continue;
        }
        nlohmann::json param = {{"name", std::string(p.name)},
                                {"in", "query"},
                                {"required", false},
                                {"description", describe(p)},
                                {"schema", schema(p, false)}};
        param["schema"].erase("description");
        // A schema with alternatives (camera: numbers or asset[:N]) is written as its first.
        const nlohmann::json &schema_of = param["schema"];
        const std::string type =
            (schema_of.contains("oneOf") ? schema_of["oneOf"][0] : schema_of).value("type", "");
        const bool list = type == "array";
        if (list) {
            param["style"] = "form";
            param["explode"] = false;
        }
        const std::string example(p.example);
        param["example"] = list               ? nlohmann::json::parse("[" + example + "]")
                           : type == "string" ? nlohmann::json(example)
                                              : nlohmann::json::parse(example);
        params.push_back(param);
    }
    return params;
}

/// The scene document's schema: the model, textures, material and lights, and every parameter
/// with a document key, under its object.
nlohmann::json scene_document_schema() {
    nlohmann::json properties = {
        {"mesh", {{"type", "object"}}},
        {"gltf", {{"description", "a data: URI of a GLB or glTF, or an inline glTF object"}}},
        {"textures", {{"type", "object"}}},
        {"material", {{"type", "object"}}},
        {"lights", {{"type", "array"}, {"maxItems", 8}}}};
    for (const Parameter &p : parameters()) {
        const auto dot = p.document.find('.');
        if (p.document.empty()) {
            continue;
        }
        if (dot == std::string_view::npos) {
            properties[std::string(p.document)] = schema(p, true);
            continue;
        }
        auto &object = properties[std::string(p.document.substr(0, dot))];
        object["type"] = "object";
        object["additionalProperties"] = false;
        object["properties"][std::string(p.document.substr(dot + 1))] = schema(p, true);
    }
    // "environment" also takes an image (docs/shading.md), read by the document parser.
    nlohmann::json &environment = properties["environment"];
    environment = {
        {"anyOf",
         {environment,
          {{"type", "string"},
           {"pattern", "^data:"},
           {"description", "an equirectangular Radiance .hdr or OpenEXR .exr as a data: URI"}}}}};
    return {{"type", "object"},
            {"description", "dot3's scene document (docs/scene-document.md in the repository): "
                            "mesh or gltf, and what the properties say"},
            {"additionalProperties", false},
            {"properties", properties}};
}

nlohmann::json with_asset(nlohmann::json params) {
    params.push_back(asset_parameter());
    return params;
}

// `responses` with the errors every /v1/ work route may answer.
nlohmann::json with_errors(nlohmann::json responses) {
    responses["400"] =
        error_ref("malformed request or invalid parameter; bad_transfer_encoding for a "
                  "Transfer-Encoding other than chunked alone, or beside Content-Length");
    responses["401"] = error_ref("bearer token required (when auth is on)");
    responses["403"] =
        error_ref("forbidden_origin (an Origin not dot3d's own nor in --allowed-origins) or "
                  "forbidden_host (on loopback, a Host not local nor in --allowed-hosts)");
    responses["405"] = error_ref("another method; see Allow");
    responses["413"] = error_ref("body or model over a limit");
    responses["415"] = error_ref("unsupported media type or image format");
    responses["422"] = error_ref(
        "well-formed but unusable (index out of range, normal map without UVs, forbidden URI)");
    responses["429"] = error_ref("queue full; see Retry-After");
    nlohmann::json unavailable =
        error_ref("not ready, render deadline passed, or busy (request bodies in flight "
                  "at --inflight-body-limit; see Retry-After)");
    unavailable["headers"] = {{"Retry-After", {{"schema", {{"type", "integer"}}}}}};
    responses["503"] = unavailable;
    return responses;
}

// The 200 of a render and of a job's result: PNG, JPEG or WebP as `format` (or Accept) chose.
// X-Dot3-Notes (server/notes.hpp): what the work skipped, decoded or read leniently.
nlohmann::json notes_header() {
    return {{"description",
             "present when there is something to say: a JSON array of strings (ASCII), at most 32, "
             "e.g. a bad optional glTF field ignored, points skipped, Draco data decoded"},
            {"schema", {{"type", "string"}}}};
}

nlohmann::json image_response() {
    const nlohmann::json binary = {{"schema", {{"type", "string"}, {"format", "binary"}}}};
    return {{"description",
             "the rendered image, in the format `format` or Accept chose: one render, a sheet "
             "(frames, views, turntable), or with animated=1 an animated WebP (image/webp) or "
             "APNG (image/png)"},
            {"headers",
             {{"ETag", {{"schema", {{"type", "string"}}}}},
              {"Vary", {{"schema", {{"type", "string"}, {"enum", {"Accept"}}}}}},
              {"X-Dot3-Notes", notes_header()}}},
            {"content", {{"image/png", binary}, {"image/jpeg", binary}, {"image/webp", binary}}}};
}

// The Accept header of a render (dot3/encode.hpp, negotiate_format) and its 406.
nlohmann::json accept_parameter() {
    return {{"name", "Accept"},
            {"in", "header"},
            {"required", false},
            {"description",
             "image/png, image/jpeg, image/webp with q-values: where the query names no format, "
             "the format with the highest q that the header names exactly (ties: png, webp, "
             "jpeg) is used, over the document's output.format; wildcards alone leave the "
             "document's format (or PNG). A header allowing none of the three is 406 "
             "not_acceptable unless the query names a format"},
            {"schema", {{"type", "string"}}}};
}

// The security scheme and the schemas the paths refer to.
nlohmann::json components() {
    nlohmann::json c;
    c["securitySchemes"]["bearer"] = {{"type", "http"}, {"scheme", "bearer"}};
    c["schemas"]["Error"] = {
        {"type", "object"},
        {"properties",
         {{"error",
           {{"type", "object"},
            {"properties",
             {{"code", {{"type", "string"}}}, {"message", {{"type", "string"}}}, {"details", {}}}},
            {"required", {"code", "message"}}}}}},
        {"required", {"error"}}};
    c["schemas"]["SceneDocument"] = scene_document_schema();
    c["schemas"]["LintReport"] = {
        {"type", "object"},
        {"properties",
         {{"ok", {{"type", "boolean"}}},
          {"summary", {{"type", "object"}}},
          {"issues", {{"type", "array"}, {"items", {{"type", "object"}}}}}}}};
    c["schemas"]["Job"] = {
        {"type", "object"},
        {"properties",
         {{"id",
           {{"type", "string"},
            {"pattern", "^[0-9a-f]{32}$"},
            {"description",
             "128 bits from a CSPRNG: whoever holds the id may read and delete the job"}}},
          {"status",
           {{"type", "string"}, {"enum", {"queued", "running", "done", "failed", "cancelled"}}}},
          {"error", {{"$ref", "#/components/schemas/Error"}}},
          {"result", {{"type", "string"}}},
          {"notes",
           {{"type", "array"},
            {"items", {{"type", "string"}}},
            {"description", "once done: the render's notes, as its X-Dot3-Notes header"}}}}}};
    return c;
}

// POST /v1/render, /v1/tangents and /v1/lint: answered once the work is done.
void add_work_paths(nlohmann::json &paths) {
    paths["/v1/render"]["post"] = {
        {"summary", "Render a model or scene document to PNG, JPEG or WebP"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"parameters", with_asset(render_parameters())},
        {"requestBody", work_body()},
        {"responses", with_errors({{"200", image_response()},
                                   {"304", {{"description", "If-None-Match matched"}}}})}};
    paths["/v1/render"]["post"]["parameters"].push_back(accept_parameter());
    paths["/v1/render"]["post"]["responses"]["406"] =
        error_ref("not_acceptable: Accept allows none of image/png, image/jpeg, image/webp");
    paths["/v1/tangents"]["post"] = {
        {"summary", "The asset as GLB with TANGENT on every primitive with UVs"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"parameters",
         {{{"name", "basis"},
           {"in", "query"},
           {"schema", {{"type", "string"}, {"enum", {"mikktspace", "seed"}}}}},
          asset_parameter()}},
        {"requestBody", work_body()},
        {"responses",
         with_errors({{"200",
                       {{"description", "GLB"},
                        {"headers", {{"X-Dot3-Notes", notes_header()}}},
                        {"content",
                         {{"model/gltf-binary",
                           {{"schema", {{"type", "string"}, {"format", "binary"}}}}}}}}}})}};
    paths["/v1/lint"]["post"] = {
        {"summary", "Lint report of the asset's texture mapping and tangents"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"parameters",
         {{{"name", "max_stretch"},
           {"in", "query"},
           {"description", "uv_stretched past this ratio of the texture gradients (default 2)"},
           {"schema", {{"type", "number"}, {"minimum", 1}, {"maximum", 1000}}}},
          {{"name", "max_skew"},
           {"in", "query"},
           {"description", "uv_skewed past this many degrees from orthogonal (default 30)"},
           {"schema", {{"type", "number"}, {"minimum", 0}, {"maximum", 90}}}},
          {{"name", "max_seam"},
           {"in", "query"},
           {"description", "seam_visible past this many degrees across a UV seam (default 10)"},
           {"schema", {{"type", "number"}, {"minimum", 0}, {"maximum", 180}}}},
          asset_parameter()}},
        {"requestBody", work_body()},
        {"responses",
         with_errors({{"200",
                       {{"description", "report"},
                        {"content",
                         {{"application/json",
                           {{"schema", {{"$ref", "#/components/schemas/LintReport"}}}}}}}}}})}};
}

// The asset store: uploads, metadata, removal and the cacheable render.
void add_asset_paths(nlohmann::json &paths) {
    const nlohmann::json bearer = {{{"bearer", nlohmann::json::array()}}};
    const nlohmann::json id_param = {
        {"name", "id"},
        {"in", "path"},
        {"required", true},
        {"description", "SHA-256 of the canonical upload"},
        {"schema", {{"type", "string"}, {"pattern", "^[0-9a-f]{64}$"}}}};
    const nlohmann::json stored = {
        {"type", "object"},
        {"properties", {{"id", {{"type", "string"}, {"pattern", "^[0-9a-f]{64}$"}}}}},
        {"required", {"id"}}};
    const auto stored_response = [&](const char *description) {
        return nlohmann::json{{"description", description},
                              {"headers", {{"Location", {{"schema", {{"type", "string"}}}}}}},
                              {"content", {{"application/json", {{"schema", stored}}}}}};
    };
    const auto upload_responses = [&] {
        nlohmann::json r = with_errors(
            {{"201", stored_response("stored")}, {"200", stored_response("already stored")}});
        r["413"] = error_ref("body over --body-limit, or too_large: the asset alone is over the "
                             "store's budget (--asset-store-mb), named in the message");
        return r;
    };
    paths["/v1/assets"]["post"] = {
        {"summary", "Store a model (any body /v1/render takes); its id is the SHA-256 of the "
                    "canonical upload: the file itself when sent alone"},
        {"security", bearer},
        {"requestBody", model_body()},
        {"responses", upload_responses()}};
    nlohmann::json put_responses = upload_responses();
    put_responses["400"] = error_ref(
        "asset_id_mismatch: the body's canonical SHA-256 is not the id; or a malformed request");
    paths["/v1/assets/{id}"]["put"] = {{"summary", "Store a model under its id"},
                                       {"security", bearer},
                                       {"parameters", {id_param}},
                                       {"requestBody", model_body()},
                                       {"responses", put_responses}};
    const nlohmann::json unknown =
        error_ref("asset_unknown: this replica holds no such asset for this client");
    paths["/v1/assets/{id}"]["get"] = {
        {"summary", "A stored asset's metadata (HEAD: whether it is stored)"},
        {"security", bearer},
        {"parameters", {id_param}},
        {"responses",
         {{"200",
           {{"description", "metadata"},
            {"content",
             {{"application/json",
               {{"schema",
                 {{"type", "object"},
                  {"properties",
                   {{"id", {{"type", "string"}}},
                    {"kind", {{"type", "string"}, {"enum", {"glb", "gltf", "scene", "multipart"}}}},
                    {"bytes", {{"type", "integer"}}},
                    {"stored", {{"type", "string"}, {"format", "date-time"}}},
                    {"triangles", {{"type", {"integer", "null"}}}},
                    {"render", {{"type", "string"}}}}}}}}}}}}},
          {"404", unknown}}}};
    paths["/v1/assets/{id}"]["delete"] = {
        {"summary", "Remove a stored asset"},
        {"security", bearer},
        {"parameters", {id_param}},
        {"responses", {{"204", {{"description", "removed"}}}, {"404", unknown}}}};
    nlohmann::json render_params = render_parameters();
    render_params.push_back(id_param);
    nlohmann::json image = image_response();
    image["headers"]["Cache-Control"] = {{"schema", {{"type", "string"}}},
                                         {"description", "public, max-age=31536000, immutable"}};
    nlohmann::json rendered =
        with_errors({{"200", image},
                     {"304",
                      {{"description", "If-None-Match matched the ETag (of the id, the "
                                       "parameters and dot3's version)"}}}});
    rendered["404"] = unknown;
    paths["/v1/assets/{id}/render"]["get"] = {
        {"summary", "Render a stored asset: a cacheable URL (ETag, Cache-Control immutable)"},
        {"security", bearer},
        {"parameters", render_params},
        {"responses", rendered}};
}

// POST /v1/jobs, and each job's status, cancellation and result.
void add_job_paths(nlohmann::json &paths) {
    nlohmann::json job_parameters = with_asset(render_parameters());
    job_parameters.push_back(
        {{"name", "Idempotency-Key"},
         {"in", "header"},
         {"required", false},
         {"description",
          "1-128 of A-Z a-z 0-9 . _ : -; a retried submission with the same key "
          "and the same request (method, path, query, Content-Type, body, "
          "Accept) gets the same job (Idempotent-Replayed: true) while that job is kept; the "
          "same key with another request is 422 idempotency_conflict. Keys are "
          "scoped per Authorization header"},
         {"schema", {{"type", "string"}, {"maxLength", 128}}}});
    nlohmann::json submitted = with_errors(
        {{"202",
          {{"description", "queued (or replayed: Idempotent-Replayed: true)"},
           {"headers",
            {{"Location", {{"schema", {{"type", "string"}}}}},
             {"Idempotent-Replayed", {{"schema", {{"type", "string"}}}}}}},
           {"content",
            {{"application/json", {{"schema", {{"$ref", "#/components/schemas/Job"}}}}}}}}}});
    submitted["422"] =
        error_ref("idempotency_conflict: the Idempotency-Key was used with a different request");
    job_parameters.push_back(accept_parameter());
    submitted["406"] =
        error_ref("not_acceptable: Accept allows none of image/png, image/jpeg, image/webp");
    paths["/v1/jobs"]["post"] = {{"summary", "Queue an asynchronous render"},
                                 {"security", {{{"bearer", nlohmann::json::array()}}}},
                                 {"parameters", job_parameters},
                                 {"requestBody", work_body()},
                                 {"responses", submitted}};
    const nlohmann::json id_param = {
        {{"name", "id"}, {"in", "path"}, {"required", true}, {"schema", {{"type", "string"}}}}};
    paths["/v1/jobs/{id}"]["get"] = {
        {"summary", "A job's status"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"parameters", id_param},
        {"responses",
         {{"200",
           {{"description", "status"},
            {"content",
             {{"application/json", {{"schema", {{"$ref", "#/components/schemas/Job"}}}}}}}}},
          {"404", error_ref("no such job (or expired, or dropped for room)")}}}};
    paths["/v1/jobs/{id}"]["delete"] = {
        {"summary", "Cancel a job, or delete a finished one"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"parameters", id_param},
        {"responses",
         {{"200", {{"description", "cancelled"}}}, {"404", error_ref("no such job")}}}};
    paths["/v1/jobs/{id}/result"]["get"] = {
        {"summary", "A finished job's PNG"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"parameters", id_param},
        {"responses",
         {{"200", image_response()},
          {"404",
           error_ref("no such job (or expired, or dropped for room: --max-jobs, --max-job-bytes)")},
          {"409", error_ref("not done yet")},
          {"413",
           error_ref("too_large: the result was larger than --max-job-bytes (the job failed)")}}}};
}

// The probes, metrics, this document, the preview page and the samples.
void add_service_paths(nlohmann::json &paths) {
    paths["/healthz"]["get"] = {{"summary", "Alive"},
                                {"responses", {{"200", {{"description", "ok"}}}}}};
    paths["/readyz"]["get"] = {
        {"summary", "A render context works"},
        {"responses",
         {{"200", {{"description", "ready"}}}, {"503", error_ref("not ready or shutting down")}}}};
    paths["/metrics"]["get"] = {
        {"summary", "Prometheus metrics"},
        {"responses",
         {{"200",
           {{"description", "text exposition format"},
            {"content", {{"text/plain", {{"schema", {{"type", "string"}}}}}}}}}}}};
    paths["/openapi.json"]["get"] = {{"summary", "This document"},
                                     {"responses", {{"200", {{"description", "OpenAPI 3"}}}}}};
    paths["/"]["get"] = {{"summary", "The preview page (HTML)"},
                         {"responses", {{"200", {{"description", "text/html"}}}}}};
    paths["/static/{file}"]["get"] = {
        {"summary",
         "The preview page's script and style sheet (app.js, app.css), embedded in dot3d"},
        {"parameters",
         {{{"name", "file"},
           {"in", "path"},
           {"required", true},
           {"schema", {{"type", "string"}}}}}},
        {"responses",
         {{"200", {{"description", "the file"}}}, {"404", error_ref("no such file")}}}};
    paths["/v1/samples"]["get"] = {
        {"summary", "The built-in sample scenes: [{ name, title, description, url }]"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"responses", {{"200", {{"description", "{ samples: [...] }"}}}}}};
    paths["/v1/samples/{name}"]["get"] = {
        {"summary", "A sample scene document, generated by dot3d (POST it to /v1/render)"},
        {"security", {{{"bearer", nlohmann::json::array()}}}},
        {"parameters",
         {{{"name", "name"},
           {"in", "path"},
           {"required", true},
           {"schema", {{"type", "string"}}}}}},
        {"responses",
         {{"200", {{"description", "a scene document"}}}, {"404", error_ref("no such sample")}}}};
}

nlohmann::json build() {
    nlohmann::json doc;
    doc["openapi"] = "3.0.3";
    doc["info"] = {
        {"title", "dot3d"},
        {"version", "1"},
        {"description", "Renders bump-mapped 3D assets (texture-space DOT3 bump mapping) to PNG."}};
    doc["components"] = components();
    auto &paths = doc["paths"];
    add_work_paths(paths);
    add_job_paths(paths);
    add_asset_paths(paths);
    add_service_paths(paths);
    return doc;
}

} // namespace

const std::string &openapi_json() {
    static const std::string kText = build().dump(2) + "\n";
    return kText;
}

} // namespace dot3::server
