// The output directory of `symscan grammar` (format symscan.grammar/1, docs/output-format.md,
// docs/schema/grammar.schema.json):
//   grammar.json        the grammar: input, transformations, docking sites, dockers,
//                       non-terminals, rules, grids, stats, timings
//   grammar.txt         the same, one rule per line, for a person
//   sites.ply           every docking-site curve as PLY edges (site, nonterminal, secondary)
//   dockers/site_NNN_primary.ply, site_NNN_secondary.ply
//                       each docker's geometry cut out of the mesh along the voxel boundaries,
//                       with its non-terminal as the face property `nonterminal`
//   rules/rule_NNN.ply  the start symbol's rules' terminal geometry (a docker's rule has as its
//                       terminal the docker's geometry outside the dockers of its sites)
// Transformations and geometry are written in the input's own coordinates (absolute).
#pragma once

#include <string>

#include "engine/core/status.h"
#include "engine/io/json.h"
#include "engine/pipeline/grammar_pipeline.h"

namespace symscan {

struct GrammarOutputInfo {
  std::string input_file;  // as the user named it
};

// grammar.json's content (files named as WriteGrammarOutput writes them).
Json GrammarJson(const GrammarRunResult& result, const GrammarOutputInfo& info);
// grammar.txt's content.
std::string GrammarText(const GrammarRunResult& result, const GrammarOutputInfo& info);
// Writes every file into `dir` (created). INVALID_ARGUMENT without the result's geometry or
// when `dir` cannot be created, INTERNAL on an I/O error, CANCELLED when stopped. The start
// rules' meshes carry nonterminal -1 (the start symbol).
Status WriteGrammarOutput(const GrammarRunResult& result, const std::string& dir, const GrammarOutputInfo& info,
                          Progress& progress = NullProgress());

}  // namespace symscan
