#pragma once
// Quality figures of an atlas (issue 3, `machtex atlas`): implementation pending.
