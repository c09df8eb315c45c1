#pragma once

// For tests with two participants in one process: without this, Fast DDS hands user data from
// one to the other in memory, past the transport (its drops, its payload pools). Agents are one
// process each, so for them every sample goes through it. Call before the first participant.

#include <fastrtps/xmlparser/XMLProfileManager.h>

namespace canopy::dds::testing {

inline void deliverThroughTheTransport() {
  static const bool kOnce = [] {
    eprosima::fastrtps::LibrarySettingsAttributes settings;
    settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
    return true;
  }();
  (void)kOnce;
}

}  // namespace canopy::dds::testing
