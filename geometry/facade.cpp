// Procedural demo scenes: implementation pending (issue 2).
