<?xml version="1.0"?>
<!-- dynval bad-input corpus: the root element is <sdf> -->
<sdf version="1.6"><model name="paper-2r"/></sdf>
