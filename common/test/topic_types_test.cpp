// SPDX-License-Identifier: MIT
// The topic-type list (lpz/topic_types.hpp) and the field lists (fields.hpp)
// against the contract itself (idl/lpzdds.idl): a type or a field added to
// one and not the other fails here, naming it.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "dds/fields.hpp"

namespace {

struct IdlStruct {
  bool keyed = false;
  std::vector<std::string> members;
};

// Every struct of the IDL file with its members' names in order.
std::map<std::string, IdlStruct> idl_structs() {
  std::ifstream in(LPZ_IDL_FILE);
  EXPECT_TRUE(in) << "cannot read " << LPZ_IDL_FILE;
  std::stringstream text;
  std::string line;
  while (std::getline(in, line)) text << line.substr(0, line.find("//")) << "\n";  // without comments
  const std::string idl = text.str();
  std::map<std::string, IdlStruct> out;
  const std::regex head(R"(struct\s+(\w+)\s*\{([^}]*)\})");
  const std::regex member(R"((\w+)\s*(\[[^\]]*\])?\s*;)");
  for (std::sregex_iterator s(idl.begin(), idl.end(), head), end; s != end; ++s) {
    IdlStruct st;
    const std::string body = (*s)[2];
    st.keyed = body.find("@key") != std::string::npos;
    for (std::sregex_iterator m(body.begin(), body.end(), member); m != end; ++m) st.members.push_back((*m)[1]);
    out[(*s)[1]] = st;
  }
  return out;
}

#define LPZ_NAME(field) #field,
#define LPZ_FIELD_LIST(Type) {#Type, {LPZ_FIELDS_##Type(LPZ_NAME)}},
#define LPZ_TOPIC_FIELD_LIST(Type, id) LPZ_FIELD_LIST(Type)
// Structs nested in topic types (not topics themselves) have field lists too.
const std::map<std::string, std::vector<std::string>> kFieldLists = {
    LPZ_ALL_TOPIC_TYPES(LPZ_TOPIC_FIELD_LIST) LPZ_FIELD_LIST(Parameter) LPZ_FIELD_LIST(BodyShape)
        LPZ_FIELD_LIST(RaySensor) LPZ_FIELD_LIST(DriveChange)};
#define LPZ_TOPIC_NAME(Type, id) #Type,
const std::vector<std::string> kTopicTypes = {LPZ_ALL_TOPIC_TYPES(LPZ_TOPIC_NAME)};

TEST(TopicTypes, TheListHoldsEveryKeyedStructOfTheIdl) {
  const auto idl = idl_structs();
  ASSERT_GT(idl.size(), 10u) << "the IDL parsed into too few structs";
  const std::set<std::string> listed(kTopicTypes.begin(), kTopicTypes.end());
  EXPECT_EQ(listed.size(), kTopicTypes.size()) << "a type is listed twice";
  for (const auto& [name, st] : idl) {
    if (!st.keyed) continue;
    EXPECT_TRUE(listed.count(name)) << name << " is a topic type of the IDL missing from LPZ_ALL_TOPIC_TYPES";
  }
  for (const auto& name : kTopicTypes) {
    const auto it = idl.find(name);
    ASSERT_NE(it, idl.end()) << name << " is listed in LPZ_ALL_TOPIC_TYPES but not in the IDL";
    EXPECT_TRUE(it->second.keyed) << name << " has no @key";
  }
}

TEST(TopicTypes, EveryFieldListMatchesItsIdlStruct) {
  const auto idl = idl_structs();
  for (const auto& [name, st] : idl) {
    const auto fields = kFieldLists.find(name);
    ASSERT_NE(fields, kFieldLists.end()) << "the IDL's struct " << name << " has no LPZ_FIELDS_" << name << " list";
    EXPECT_EQ(fields->second, st.members) << "LPZ_FIELDS_" << name << " (common/src/dds/fields.hpp) and the IDL differ";
  }
  EXPECT_EQ(kFieldLists.size(), idl.size()) << "a field list for a struct the IDL does not have";
}

}  // namespace
